add_library(ecotraj_ocp
  atomic_file.cc
  dataset.cc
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
  PRIVATE Ceres::ceres nlohmann_json::nlohmann_json Threads::Threads SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixdense_shared ecotraj::warnings)
target_compile_definitions(ecotraj_ocp PRIVATE ECOTRAJ_VERSION_STRING="${PROJECT_VERSION}")
