// Grid coordinates to joint configurations. A joint-space grid's coordinates are the joint
// angles themselves (rad). A Cartesian grid's coordinates are tool positions x, y, z (m) in the
// robot's root frame with the config's fixed orientation (roll, pitch, yaw about the root axes);
// they are mapped to joints by the closed-form UR inverse kinematics (dynamics/ur_kinematics.h)
// on the config's named branch, after checking that the robot's kinematics are the config's DH
// geometry. Every configuration must lie inside the joint limits.
//
// Shortest joint paths (Cartesian grids). The IK gives angles in (-pi, pi], but a revolute joint
// at q and at q + 2 pi k has the same pose, and the UR5e's joints reach +-2 pi. Of those
// 2pi-equivalents (within the joint's limits; every one for a continuous joint,
// dynamics/joint_wrap.h):
//   a start takes the one nearest the reference configuration, so all starts lie on one sheet
//     around it rather than on both sides of the +-pi seam;
//   a goal takes, in the task it forms with its start (MakeTask), the one nearest that start, so
//     |qf_i - q0_i| <= pi whenever the limits allow (where the short way leaves the limits the
//     joint keeps the long way inside them).
// The reference is the config's "reference_configuration" (rad, one per joint) or, by default,
// the IK solution of the centre of the start ranges on the branch (the branch's typical pose in
// the grid's own workspace; the middle of the joint limits, 0 for a continuous joint, when the
// centre is unreachable). The middle of the UR5e's limits (q = 0) would not do: the paper's
// workspace lies at shoulder_pan ~ +-pi, right on the seam nearest 0.
// A joint grid's coordinates are joint angles chosen by the config and are taken as given.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/dynamics/ur_kinematics.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::ocp {

class CoordinateMap {
 public:
  /// Keeps references to both. Throws DatasetError for a Cartesian config on a robot that is
  /// not a 6-joint arm of its ur_geometry, with an unknown IK branch, or with a
  /// reference_configuration that does not have one finite angle per joint.
  CoordinateMap(const DatasetConfig& config, const dynamics::Robot& robot);
  /// Both are kept by reference: temporaries would dangle.
  CoordinateMap(DatasetConfig&&, const dynamics::Robot&) = delete;
  CoordinateMap(const DatasetConfig&, dynamics::Robot&&) = delete;

  /// The joint configuration `q` (nv entries) for grid coordinates; for a Cartesian grid each
  /// joint's 2pi-equivalent within its limits nearest the reference (file comment). Returns false
  /// and writes why (naming the coordinates) when a pose is unreachable on the branch or no
  /// equivalent lies inside the limits.
  bool ToJoints(const Eigen::VectorXd& coordinates, Eigen::VectorXd* q, std::string* why) const;

  /// The task from `q0` to `qf` (both from ToJoints) in `tf`: for a Cartesian grid with the goal's
  /// 2pi-equivalents within the limits nearest q0 (file comment); a joint grid's as given.
  Task MakeTask(const Eigen::VectorXd& q0, const Eigen::VectorXd& qf, double tf) const;

  /// The reference configuration of a Cartesian grid (nv entries); empty for a joint grid.
  const Eigen::VectorXd& reference() const { return reference_; }

 private:
  const DatasetConfig& config_;
  const dynamics::Robot& robot_;
  dynamics::UrGeometry geometry_;
  Eigen::Isometry3d root_from_dh0_ = Eigen::Isometry3d::Identity();  ///< cartesian only
  dynamics::UrIkBranch branch_;
  Eigen::VectorXd reference_;  ///< cartesian only

  // The IK solution on the branch in (-pi, pi], or false with why.
  bool Solve(const Eigen::VectorXd& coordinates, Eigen::VectorXd* q, std::string* why) const;
};

}  // namespace ecotraj::ocp
