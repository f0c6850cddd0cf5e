add_subdirectory(base)

# Robots (URDF + actuator file) and the rigid-body algorithms.
ecotraj_add_library(dynamics
  SOURCES actuator.cc joint_wrap.cc kdl_chain.cc model.cc rnea.cc rnea_batch.cc rnea_derivatives.cc
          robot_loader.cc urdf_chain.cc ur_kinematics.cc
  PUBLIC Eigen3::Eigen ecotraj::base
  PRIVATE ecotraj::kdl ecotraj::urdfdom nlohmann_json::nlohmann_json)
ecotraj_install_headers(dynamics EXCLUDE kdl_chain.h avx2_math.h)
