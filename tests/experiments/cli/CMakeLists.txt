ecotraj_add_test(dynamics_command_test SOURCES dynamics_command_test.cc
                 LIBS ecotraj::cli ecotraj::dynamics nlohmann_json::nlohmann_json)
