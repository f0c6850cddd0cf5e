find_package(benchmark REQUIRED)
add_executable(dynamics_benchmark dynamics_benchmark.cc)
target_link_libraries(dynamics_benchmark PRIVATE ecotraj::dynamics ecotraj::kdl benchmark::benchmark
                                                 ecotraj::warnings)

add_executable(oracle_benchmark oracle_benchmark.cc)
target_link_libraries(oracle_benchmark PRIVATE ecotraj::ocp benchmark::benchmark ecotraj::warnings)
target_include_directories(oracle_benchmark PRIVATE ${PROJECT_BINARY_DIR}/include)

add_executable(planner_benchmark planner_benchmark.cc)
target_link_libraries(planner_benchmark PRIVATE ecotraj::planner ecotraj::ocp benchmark::benchmark
                                                ecotraj::warnings)
target_include_directories(planner_benchmark PRIVATE ${PROJECT_BINARY_DIR}/include)

# `ecotraj plan --tasks` throughput (not a Google Benchmark: it runs the command line in-process).
add_executable(plan_batch_benchmark plan_batch_benchmark.cc)
target_link_libraries(plan_batch_benchmark PRIVATE ecotraj::cli nlohmann_json::nlohmann_json
                                                   ecotraj::warnings)
target_include_directories(plan_batch_benchmark PRIVATE ${PROJECT_BINARY_DIR}/include)
