// The const description of a robot: a serial chain of n revolute joints with its inertias,
// limits and actuators. Algorithms (rnea.h, rnea_derivatives.h, ...) take a Model and write into
// a Data workspace made from it (data.h), in the pinocchio manner.
//
// Frames. Frame "root" is the URDF's root link. Joint frame i (0-based) is the URDF child-link
// frame of the i-th movable joint: at q_i = 0 it sits at `joint_placement[i]` in joint frame i-1
// (in the root frame for i = 0), and it rotates by q_i about `joint_axis[i]` (a unit vector in
// joint frame i). Body i is everything rigidly attached to joint frame i (the child link and every
// link hanging from it by fixed joints, merged). The tool frame is the chain's last link, at
// `tool_placement` in joint frame n-1. Units: SI (m, kg, rad, s, N m).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "ecotraj/dynamics/actuator.h"

namespace ecotraj::dynamics {

/// Mass properties of a rigid body in the body's frame.
struct BodyInertia {
  double mass = 0.0;                                  ///< kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      ///< centre of mass, m
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< about the CoM, kg m^2

  /// Adds `other`, given in a frame placed at `pose` in this body's frame (parallel-axis theorem).
  void Merge(const BodyInertia& other, const Eigen::Isometry3d& pose);
};

/// The limits of one joint, from the URDF's <limit> and overridable in the actuator file
/// (robot_loader.h: "effort_limit_nm", "velocity_limit_rad_s", "position_lower_rad",
/// "position_upper_rad"). The oracle holds them when OracleOptions::limits is on
/// (min_energy_problem.h) and ocp/limits.h checks any trajectory against them:
///     |u_i| <= effort,   |v_i| <= velocity,   lower <= q_i <= upper,
/// u_i the full joint torque (inverse dynamics with friction). A limit that is absent is stored
/// as 0 for effort and velocity and as -inf / +inf for the position (a continuous joint).
struct JointLimits {
  double lower = 0.0;     ///< rad; -inf for none
  double upper = 0.0;     ///< rad; +inf for none
  double velocity = 0.0;  ///< rad / s; 0 = none (the URDF gives none or 0)
  double effort = 0.0;    ///< N m; 0 = none (the URDF gives none or 0)

  bool has_effort() const { return effort > 0.0; }
  bool has_velocity() const { return velocity > 0.0; }
  bool has_lower() const { return lower > -1e300; }
  bool has_upper() const { return upper < 1e300; }
};

struct Model {
  std::string name;
  std::vector<std::string> joint_names;            ///< n
  std::vector<Eigen::Isometry3d> joint_placement;  ///< n, see the file comment
  std::vector<Eigen::Vector3d> joint_axis;         ///< n, unit vectors
  std::vector<BodyInertia> bodies;                 ///< n
  std::vector<JointLimits> limits;                 ///< n
  std::vector<Actuator> actuators;                 ///< n
  Eigen::Isometry3d tool_placement = Eigen::Isometry3d::Identity();
  std::string tool_frame = "tool";
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  ///< in the root frame, m / s^2

  int nv() const { return static_cast<int>(joint_names.size()); }

  /// Checks sizes, finiteness, unit axes, positive-semidefinite inertias and actuator values.
  bool IsValid(std::string* error) const;

  /// Index of a joint by name, or -1.
  int JointIndex(const std::string& joint_name) const;

  /// Diagonal matrix R = diag(r_i) of the power model.
  Eigen::VectorXd JouleCoefficients() const;
};

}  // namespace ecotraj::dynamics
