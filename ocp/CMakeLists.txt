add_library(ecotraj_ocp
  bspline.cc
  collocation_cost.cc
  energy.cc
  min_energy_problem.cc
  residual_spline.cc
  task.cc
  verifier.cc
)
add_library(ecotraj::ocp ALIAS ecotraj_ocp)
target_include_directories(ecotraj_ocp PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ecotraj_ocp
  PUBLIC ecotraj::dynamics
  PRIVATE Ceres::ceres SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixdense_shared ecotraj::warnings)
