#Header - only helpers shared by the tests(included as "tests/common/...") and their own test.
ecotraj_add_test(common_test SOURCES common_test.cc LIBS
                     ecotraj::report ecotraj::ocp nlohmann_json::nlohmann_json)
