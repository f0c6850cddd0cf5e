set(_libs ecotraj::planner ecotraj::learning ecotraj::ocp ecotraj::dynamics)
foreach(_test planner_test planner_alloc_test candidate_trajectory_test energy_score_test
              ensemble_predictor_test gp_sample_paths_test polish_test refine_test
              plan_limits_test)
  ecotraj_add_test(${_test} SOURCES ${_test}.cc LIBS ${_libs})
endforeach()
ecotraj_add_test(model_loading_test SOURCES model_loading_test.cc
                 LIBS ${_libs} nlohmann_json::nlohmann_json)
ecotraj_add_test(planner_options_test SOURCES planner_options_test.cc LIBS ${_libs})
# The GP kernel rows' and features' baseline loops (the AVX2 ones are used wherever the CPU has
# them).
add_test(NAME GpSamplePathsPortablePath COMMAND gp_sample_paths_test)
set_tests_properties(GpSamplePathsPortablePath PROPERTIES ENVIRONMENT ECOTRAJ_NO_AVX2=1)
