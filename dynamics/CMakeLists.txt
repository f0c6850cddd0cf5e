add_library(ecotraj_dynamics
  actuator.cc
  kdl_chain.cc
  model.cc
  rnea.cc
  rnea_derivatives.cc
  robot_loader.cc
  urdf_chain.cc
  ur_kinematics.cc
)
add_library(ecotraj::dynamics ALIAS ecotraj_dynamics)
target_include_directories(ecotraj_dynamics PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(ecotraj_dynamics PRIVATE ECOTRAJ_MODELS_DIR="${ECOTRAJ_MODELS_DIR}")
target_link_libraries(ecotraj_dynamics
  PUBLIC Eigen3::Eigen ecotraj::kdl
  PRIVATE ecotraj::urdfdom nlohmann_json::nlohmann_json ecotraj::warnings)
