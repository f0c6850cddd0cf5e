ecotraj_add_test(active_learning_test SOURCES active_learning_test.cc
                 LIBS ecotraj::active_learning ecotraj::planner ecotraj::learning ecotraj::ocp
                      ecotraj::dynamics)
