find_package(benchmark REQUIRED)
add_executable(dynamics_benchmark dynamics_benchmark.cc)
target_link_libraries(dynamics_benchmark PRIVATE ecotraj::dynamics benchmark::benchmark
                                                 ecotraj::warnings)
