# The command line (`ecotraj`), benchmarks and paper-reproduction experiments. Libraries never
# link anything from here.
add_subdirectory(cli)
if(BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
