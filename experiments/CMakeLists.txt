# The command line (`ecotraj`), benchmarks and paper-reproduction experiments. Libraries never
# link anything from here. Only the command line is installed; the libraries here are static
# parts of it and of the experiment programs.
find_package(CLI11 2.1 REQUIRED)

# Tables (CSV, Markdown) and gnuplot plots (PNG) for the experiment programs.
add_library(ecotraj_report STATIC common/report.cc)
add_library(ecotraj::report ALIAS ecotraj_report)
target_include_directories(ecotraj_report PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
target_link_libraries(ecotraj_report PRIVATE ecotraj::base ecotraj::warnings)

# The paper-reproduction chain behind `ecotraj reproduce`.
add_library(ecotraj_reproduce STATIC
  reproduce/reproduce.cc
  reproduce/progress.cc
  reproduce/context.cc
  reproduce/planning.cc
  reproduce/dataset_stage.cc
  reproduce/training_stage.cc
  reproduce/savings_stage.cc
  reproduce/ablation_stage.cc
  reproduce/boundary_stage.cc
  reproduce/timing_stage.cc
  reproduce/refine_stage.cc
  reproduce/limits_stage.cc
  reproduce/active_learning_stage.cc
  reproduce/examples_stage.cc)
add_library(ecotraj::reproduce ALIAS ecotraj_reproduce)
target_include_directories(ecotraj_reproduce PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
target_link_libraries(ecotraj_reproduce
  PUBLIC ecotraj::active_learning ecotraj::planner ecotraj::learning
  PRIVATE ecotraj::report ecotraj::dataset ecotraj::ocp ecotraj::ocp_ipopt ecotraj::dynamics
          nlohmann_json::nlohmann_json ecotraj::warnings)

add_subdirectory(cli)
if(ECOTRAJ_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

add_executable(oracle_resolution oracle_resolution.cc)
target_link_libraries(oracle_resolution PRIVATE ecotraj::ocp ecotraj::warnings)
target_include_directories(oracle_resolution PRIVATE ${PROJECT_BINARY_DIR}/include)

add_executable(dataset_table dataset_table.cc)
target_link_libraries(dataset_table PRIVATE ecotraj::dataset ecotraj::warnings)
target_include_directories(dataset_table PRIVATE ${PROJECT_BINARY_DIR}/include)

add_executable(limits_sweep limits_sweep.cc)
target_link_libraries(limits_sweep PRIVATE ecotraj::ocp ecotraj::warnings)
target_include_directories(limits_sweep PRIVATE ${PROJECT_BINARY_DIR}/include)

add_executable(ipopt_crosscheck ipopt_crosscheck.cc)
target_link_libraries(ipopt_crosscheck PRIVATE ecotraj::ocp_ipopt ecotraj::ocp ecotraj::planner
                      ecotraj::warnings)
target_include_directories(ipopt_crosscheck PRIVATE ${PROJECT_BINARY_DIR}/include)
