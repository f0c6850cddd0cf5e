# The oracle: the Ceres collocation least-squares OCP, the energy evaluator, the CVODES verifier,
# and residual datasets.
ecotraj_add_library(ocp
  SOURCES bspline.cc collocation_cost.cc dataset.cc energy.cc min_energy_problem.cc
          residual_spline.cc task.cc verifier.cc
  PUBLIC ecotraj::dynamics
  PRIVATE Ceres::ceres ecotraj::kdl nlohmann_json::nlohmann_json Threads::Threads
          SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared SUNDIALS::sunlinsoldense_shared
          SUNDIALS::sunmatrixdense_shared)
target_compile_definitions(ecotraj_ocp PRIVATE ECOTRAJ_VERSION_STRING="${PROJECT_VERSION}")
ecotraj_install_headers(ocp EXCLUDE collocation_cost.h)
