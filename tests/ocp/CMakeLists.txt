set(_libs ecotraj::ocp ecotraj::dynamics Ceres::ceres)
ecotraj_add_test(verifier_test SOURCES verifier_test.cc LIBS ${_libs})
