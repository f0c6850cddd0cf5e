// Verification of a planned trajectory by simulation (SUNDIALS CVODES), on a code path
// independent of the one that planned it.
//
// The control is the planned torque u(t) = RNEA(q(t), v(t), a(t)) + friction, computed with our
// own dynamics. The simulation integrates x = (q, v) from x(0) = (q(0), 0) under that u(t), with
// accelerations from KDL (ChainDynParam mass matrix + ChainIdSolver_RNE bias torques) plus the
// actuator model's friction and reflected rotor inertia, using CVODES (BDF, dense Newton) with
// the electrical energy E = int sum r_i u_i^2 + v_i u_i dt as a CVODES quadrature.
#pragma once

#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::ocp {

struct VerificationOptions {
  double relative_tolerance = 1e-10;
  double absolute_tolerance = 1e-12;
  int deviation_samples = 200;  ///< uniform times at which |q_sim - q_plan| is checked (plus tf)
  long max_steps = 200000;      ///< CVODES step budget for the whole horizon

  bool IsValid(std::string* error) const;
};

struct Verification {
  bool integrated = false;               ///< CVODES reached tf
  std::string message;                   ///< why not, when !integrated
  double terminal_position_error = 0.0;  ///< max_i |q_sim,i(tf) - q_plan,i(tf)|, rad
  double terminal_velocity_error = 0.0;  ///< max_i |v_sim,i(tf) - v_plan,i(tf)|, rad/s
  double max_deviation = 0.0;            ///< max over samples and joints of |q_sim - q_plan|, rad
  double energy_j = 0.0;                 ///< simulated electrical energy, J
  long steps = 0;                        ///< CVODES internal steps
};

/// Simulates `planned` on `robot` and compares. Never throws for numerical failure (reported in
/// the result); throws InvalidArgument for size mismatches or invalid options.
Verification VerifyBySimulation(const dynamics::Robot& robot, const Trajectory& planned,
                                const VerificationOptions& options = {});

}  // namespace ecotraj::ocp
