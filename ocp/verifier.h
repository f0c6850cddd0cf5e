// Verification of a planned trajectory by simulation (SUNDIALS CVODES), on a code path
// independent of the one that planned it.
//
// The control is the planned torque u(t) = RNEA(q(t), v(t), a(t)) + friction, computed with our
// own dynamics. The simulation integrates x = (q, v) from x(0) = (q(0), 0) under that u(t), with
// accelerations from KDL (ChainDynParam mass matrix + ChainIdSolver_RNE bias torques) plus the
// actuator model's friction and reflected rotor inertia, using CVODES (BDF, dense Newton) with
// the electrical energy E = int sum r_i u_i^2 + v_i u_i dt as a CVODES quadrature.
//
// Two replays:
//   open loop  from x(0) over the whole horizon (terminal_*, max_deviation, energy_j). An
//              unstable arm (gravity) amplifies any error exponentially over long horizons, so
//              a large error here says little about the plan when tf is long: information only.
//   windowed   the horizon cut into windows of at most `window_s`; each starts from the planned
//              state (q, v) at its start and is compared with the plan at its end. It checks the
//              same thing, that u(t) drives q(t), without the amplification. `passed` is decided
//              on it: every window integrated, every window-end error within the tolerances, and
//              (when the planned energy is given) the summed window energies within
//              energy_tolerance * max(1 J, |E_plan|) of it.
// With tf <= window_s the two replays are the same one.
#pragma once

#include <limits>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::ocp {

struct VerificationOptions {
  double relative_tolerance = 1e-10;
  double absolute_tolerance = 1e-12;
  int deviation_samples = 200;  ///< uniform times at which |q_sim - q_plan| is checked (plus tf)
  long max_steps = 200000;      ///< CVODES step budget of each replay (and of each window)
  double window_s = 1.0;        ///< longest window of the windowed replay, s
  /// What `passed` requires of the windowed replay (max over windows and joints).
  double position_tolerance_rad = 1e-6;
  double velocity_tolerance_rad_s = 1e-5;
  double energy_tolerance = 1e-6;  ///< relative, see the file comment

  bool IsValid(std::string* error) const;
};

struct Verification {
  bool integrated = false;               ///< CVODES reached tf
  std::string message;                   ///< why not, when !integrated
  double terminal_position_error = 0.0;  ///< max_i |q_sim,i(tf) - q_plan,i(tf)|, rad
  double terminal_velocity_error = 0.0;  ///< max_i |v_sim,i(tf) - v_plan,i(tf)|, rad/s
  double max_deviation = 0.0;            ///< max over samples and joints of |q_sim - q_plan|, rad
  double energy_j = 0.0;                 ///< simulated electrical energy, J
  long steps = 0;                        ///< CVODES internal steps (open loop)

  int windows = 0;                     ///< of the windowed replay
  double window_position_error = 0.0;  ///< max over window ends and joints, rad
  double window_velocity_error = 0.0;  ///< rad/s
  double windowed_energy_j = 0.0;      ///< sum of the windows' simulated energies, J
  bool passed = false;                 ///< the windowed replay met the tolerances
  std::string failure;                 ///< why not, when !passed
};

/// Simulates `planned` on `robot` and compares. `planned_energy_j`, when finite, is the energy
/// the plan claims; the windowed energy must then match it. Never throws for numerical failure
/// (reported in the result); throws InvalidArgument for size mismatches or invalid options.
Verification VerifyBySimulation(const dynamics::Robot& robot, const Trajectory& planned,
                                const VerificationOptions& options = {},
                                double planned_energy_j = std::numeric_limits<double>::quiet_NaN());

}  // namespace ecotraj::ocp
