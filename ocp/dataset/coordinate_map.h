// Grid coordinates to joint configurations. A joint-space grid's coordinates are the joint
// angles themselves (rad). A Cartesian grid's coordinates are tool positions x, y, z (m) in the
// robot's root frame with the config's fixed orientation (roll, pitch, yaw about the root axes);
// they are mapped to joints by the closed-form UR inverse kinematics (dynamics/ur_kinematics.h)
// on the config's named branch, after checking that the robot's kinematics are the config's DH
// geometry. Every configuration must lie inside the joint limits.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/dynamics/ur_kinematics.h"
#include "ecotraj/ocp/dataset/config.h"

namespace ecotraj::ocp {

class CoordinateMap {
 public:
  /// Keeps references to both. Throws DatasetError for a Cartesian config on a robot that is
  /// not a 6-joint arm of its ur_geometry, or with an unknown IK branch.
  CoordinateMap(const DatasetConfig& config, const dynamics::Robot& robot);

  /// The joint configuration `q` (nv entries) for grid coordinates. Returns false and writes why
  /// (naming the coordinates) when a pose is unreachable on the branch or outside the limits.
  bool ToJoints(const Eigen::VectorXd& coordinates, Eigen::VectorXd* q, std::string* why) const;

 private:
  const DatasetConfig& config_;
  const dynamics::Robot& robot_;
  dynamics::UrGeometry geometry_;
  Eigen::Isometry3d root_from_dh0_ = Eigen::Isometry3d::Identity();  ///< cartesian only
  dynamics::UrIkBranch branch_;
};

}  // namespace ecotraj::ocp
