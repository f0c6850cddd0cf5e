add_subdirectory(cli)
ecotraj_add_test(report_test SOURCES report_test.cc LIBS ecotraj::report)
ecotraj_add_test(reproduce_test SOURCES reproduce_test.cc
                 LIBS ecotraj::cli ecotraj::report nlohmann_json::nlohmann_json)
ecotraj_add_test(limits_stage_test SOURCES limits_stage_test.cc
                 LIBS ecotraj::reproduce ecotraj::report)
