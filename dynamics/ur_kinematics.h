// Closed-form kinematics of the Universal Robots family (UR3/UR5/UR10 and their e-series).
//
// All UR arms share one geometry: six revolute joints described by the standard
// Denavit-Hartenberg parameters
//     d = (d1, 0, 0, d4, d5, d6),  a = (0, a2, a3, 0, 0, 0),  alpha = (pi/2, 0, 0, pi/2, -pi/2, 0)
// (UR5e: d1 = 0.1625, a2 = -0.425, a3 = -0.3922, d4 = 0.1333, d5 = 0.0997, d6 = 0.0996, metres).
// Frames: the DH base frame "0" is the controller's base frame, frame "6" is the tool flange
// (`tool0` of Universal Robots' description). Joint angles are the controller's angles, radians.
//
// Inverse kinematics has up to eight solutions for a pose, one per *branch*: a choice of
//   shoulder: left | right  (sign of the acos in theta1),
//   elbow:    up   | down   (sign of theta3),
//   wrist:    flip | noflip (sign of theta5).
// Branch names are "shoulder-elbow-wrist" with the words above, e.g. "right-down-noflip", and also
// accept the classic spellings "lefty|righty", "above|below", "flip|noflip" (so
// "righty-below-noflip" == "right-down-noflip"). The exact sign conventions are in the .cc file
// and in UrIkBranch.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>

namespace ecotraj::dynamics {

/// Denavit-Hartenberg parameters of a UR arm (metres). See the file comment.
struct UrGeometry {
  double d1 = 0.0;
  double a2 = 0.0;
  double a3 = 0.0;
  double d4 = 0.0;
  double d5 = 0.0;
  double d6 = 0.0;

  /// Universal Robots' published UR5e values.
  static UrGeometry Ur5e();
};

/// One of the eight inverse-kinematics branches.
struct UrIkBranch {
  bool shoulder_left =
      false;  ///< theta1 = atan2(p5y, p5x) + acos(d4 / r) + pi/2 (left) or - acos (right)
  bool elbow_up = false;    ///< theta3 > 0 (up) or theta3 < 0 (down)
  bool wrist_flip = false;  ///< theta5 < 0 (flip) or theta5 >= 0 (noflip)

  /// Canonical name, e.g. "right-down-noflip".
  std::string Name() const;
  /// Parses a name (see the file comment). Returns std::nullopt for anything else.
  static std::optional<UrIkBranch> Parse(const std::string& name);
  /// All eight branches, in a fixed order.
  static std::array<UrIkBranch, 8> All();
};

enum class UrIkStatus {
  kOk,           ///< q holds the solution on the requested branch
  kUnreachable,  ///< no solution on this branch (out of reach, or the branch does not exist there)
  kInvalidInput  ///< the target has NaN/inf entries or is not a rigid transform
};

/// "ok", "unreachable", "invalid_input".
const char* ToString(UrIkStatus status);

/// Pose of DH frame 6 in DH frame 0 for joint angles q (radians).
Eigen::Isometry3d UrForwardKinematics(const UrGeometry& geometry,
                                      const Eigen::Matrix<double, 6, 1>& q);

/// Joint angles q on `branch` whose forward kinematics is `target` (frame 6 in frame 0).
/// Angles are wrapped to (-pi, pi]. At a wrist singularity (theta5 = 0) theta6 is set to 0.
/// Never throws; `q` is written only when the status is kOk.
UrIkStatus UrInverseKinematics(const UrGeometry& geometry, const Eigen::Isometry3d& target,
                               const UrIkBranch& branch, Eigen::Matrix<double, 6, 1>* q);

}  // namespace ecotraj::dynamics
