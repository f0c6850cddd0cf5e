# The command line (`ecotraj`), benchmarks and paper-reproduction experiments. Libraries never
# link anything from here.

# Tables (CSV, Markdown) and gnuplot plots (PNG) for the experiment programs.
add_library(ecotraj_report common/report.cc)
add_library(ecotraj::report ALIAS ecotraj_report)
target_include_directories(ecotraj_report PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ecotraj_report PRIVATE ecotraj::ocp ecotraj::warnings)

# The paper-reproduction chain behind `ecotraj reproduce`.
add_library(ecotraj_reproduce reproduce/reproduce.cc)
add_library(ecotraj::reproduce ALIAS ecotraj_reproduce)
target_include_directories(ecotraj_reproduce PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ecotraj_reproduce
  PUBLIC ecotraj::learning
  PRIVATE ecotraj::report ecotraj::ocp ecotraj::dynamics nlohmann_json::nlohmann_json
          ecotraj::warnings)

add_subdirectory(cli)
if(BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

add_executable(oracle_resolution oracle_resolution.cc)
target_link_libraries(oracle_resolution PRIVATE ecotraj::ocp ecotraj::warnings)
target_include_directories(oracle_resolution PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(dataset_table dataset_table.cc)
target_link_libraries(dataset_table PRIVATE ecotraj::ocp ecotraj::warnings)
target_include_directories(dataset_table PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(dataset_table PRIVATE ECOTRAJ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
