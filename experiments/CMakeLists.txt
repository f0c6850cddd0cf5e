# The command line (`ecotraj`), benchmarks and paper-reproduction experiments. Libraries never
# link anything from here.
add_subdirectory(cli)
if(BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

add_executable(oracle_resolution oracle_resolution.cc)
target_link_libraries(oracle_resolution PRIVATE ecotraj::ocp ecotraj::warnings)
target_include_directories(oracle_resolution PRIVATE ${PROJECT_SOURCE_DIR})
