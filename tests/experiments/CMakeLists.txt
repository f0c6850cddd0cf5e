add_subdirectory(cli)
ecotraj_add_test(report_test SOURCES report_test.cc LIBS ecotraj::report)
