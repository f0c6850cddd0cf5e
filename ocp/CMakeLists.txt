# The oracle: the Ceres collocation least-squares OCP, the energy evaluator and the CVODES
# verifier.
ecotraj_add_library(ocp
  SOURCES bspline.cc collocation_cost.cc energy.cc limits.cc min_energy_problem.cc residual_spline.cc
          task.cc verifier.cc
  PUBLIC ecotraj::dynamics
  PRIVATE Ceres::ceres ecotraj::kdl SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixdense_shared)
# Public headers of ocp/ and its sub-modules (dataset/); the internal ones are excluded.
ecotraj_install_headers(ocp EXCLUDE collocation_cost.h meta_json.h read_text.h transcription.h backend.h)

add_subdirectory(dataset)
add_subdirectory(ipopt)
