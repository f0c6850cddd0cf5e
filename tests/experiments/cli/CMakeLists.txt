ecotraj_add_test(dynamics_command_test SOURCES dynamics_command_test.cc
                 LIBS ecotraj::cli ecotraj::dynamics nlohmann_json::nlohmann_json)
ecotraj_add_test(dataset_command_test SOURCES dataset_command_test.cc
                 LIBS ecotraj::cli nlohmann_json::nlohmann_json)
ecotraj_add_test(plan_command_test SOURCES plan_command_test.cc
                 LIBS ecotraj::cli ecotraj::dynamics nlohmann_json::nlohmann_json)
ecotraj_add_test(solve_command_test SOURCES solve_command_test.cc
                 LIBS ecotraj::cli ecotraj::dynamics nlohmann_json::nlohmann_json)
ecotraj_add_test(train_command_test SOURCES train_command_test.cc
                 LIBS ecotraj::cli ecotraj::learning nlohmann_json::nlohmann_json)
ecotraj_add_test(cli_test SOURCES cli_test.cc LIBS ecotraj::cli)
ecotraj_add_test(plan_batch_test SOURCES plan_batch_test.cc
                 LIBS ecotraj::cli ecotraj::dynamics nlohmann_json::nlohmann_json)
