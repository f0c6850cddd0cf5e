// Joint limits along a trajectory: the one dense check that the oracle (min_energy_problem.h) and
// the learned planner (learning/planner/) apply to every trajectory they return.
//
// For each joint i with a limit (dynamics::JointLimits; an absent limit is not checked):
//     torque     |u_i(t)| <= effort_i,     u = RNEA(q, v, a) + friction (dynamics/rnea.h)
//     velocity   |v_i(t)| <= velocity_i
//     position   lower_i <= q_i(t) <= upper_i
// sampled at `samples_per_piece` uniformly spaced times on every smooth piece of the trajectory
// (Trajectory::Breakpoints, both ends included), and at least `min_samples` in all. For the
// oracle's default resolution (12 spline intervals of 4 Gauss nodes) that is more than 10 samples
// per interval between collocation nodes.
//
// A screen comes first: the same check at `screen_stride` times the dense spacing (every piece at
// least 3 samples), which also takes, per joint and quantity (u_i / effort_i, v_i / velocity_i,
// q_i), the largest second difference D of consecutive samples within a piece. Between two
// samples H apart a smooth f exceeds the larger of them by at most H^2 max|f''| / 8 ~ D / 8; the
// screen decides alone when every limit is clear of its active band by D (eight times that
// estimate): peak + D < 1 - active_band (positions: excursion + D < -active_band). Then no
// limit is active or violated, and the report's peaks are the screen's (below the dense pass's by
// about D / 8 at most; LimitsReport::screened, samples). Otherwise, or when a sample is not
// finite, the dense pass decides and reports. For the oracle's default resolution the screen
// is a sixth of the dense pass's work (so a check it cannot decide costs 7/6 of the dense pass).
// The estimate assumes the quantities vary smoothly on the screen's spacing (a spline piece gets >=
// 15 screen samples at the defaults, a one-piece learned candidate 167): for a trajectory that may
// oscillate faster, set screen_stride = 1.
//
// Tolerance: a limit counts as held when exceeded by at most `relative_tolerance` (0.1 %) of it,
// i.e. |u_i| <= (1 + 1e-3) effort_i and |v_i| <= (1 + 1e-3) velocity_i, and a position limit when
// exceeded by at most `position_tolerance_rad`.
#pragma once

#include <string>
#include <vector>

#include "ecotraj/dynamics/model.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::ocp {

enum class LimitKind { kTorque, kVelocity, kPosition };

/// "torque", "velocity", "position".
const char* ToString(LimitKind kind);

/// A limit that the trajectory reaches (within `LimitCheckOptions::active_band`) or exceeds.
struct ActiveLimit {
  int joint = 0;
  std::string joint_name;
  LimitKind kind = LimitKind::kTorque;
  /// torque, velocity: peak |u_i| / effort_i or |v_i| / velocity_i (1 = on the limit);
  /// position: the largest excursion past a bound, max(q_i - upper_i, lower_i - q_i) in rad
  /// (0 = on the bound, negative inside).
  double peak = 0.0;
  bool violated = false;  ///< beyond the tolerance
};

struct LimitCheckOptions {
  int samples_per_piece = 64;            ///< per smooth piece, both ends included; >= 2
  int min_samples = 1000;                ///< in all (more per piece when there are few pieces)
  double relative_tolerance = 1e-3;      ///< on torque and velocity ratios
  double position_tolerance_rad = 1e-3;  ///< on position excursions
  /// A limit is listed as active when its ratio is >= 1 - active_band (positions: excursion
  /// >= -active_band rad).
  double active_band = 1e-3;
  /// The screen's spacing in dense spacings (>= 1; 1: no screen, the dense pass always).
  int screen_stride = 6;

  bool IsValid(std::string* error) const;
};

struct LimitsReport {
  bool checked = false;                     ///< false: no check was made (limits switched off)
  bool feasible = true;                     ///< every limit held within the tolerance
  double max_torque_ratio = 0.0;            ///< max over limited joints and samples of |u|/effort
  double max_velocity_ratio = 0.0;          ///< max of |v| / velocity
  double max_position_violation_rad = 0.0;  ///< max(0, largest excursion past a bound)
  std::vector<ActiveLimit> active;          ///< joint by joint, torque, velocity, position
  int samples = 0;                          ///< times checked
  /// The screen decided (every limit clear of its band by the margin; the file comment): the
  /// peaks are the screen's samples' and `samples` its count.
  bool screened = false;
  /// When screened: the largest second difference D of the screen over the limited
  /// quantities (ratios and rad); the dense peaks exceed the screen's by about D / 8 at most.
  double screen_margin = 0.0;

  /// The largest excess over any limit, in the tolerance's units (0 when all hold):
  /// max(max_torque_ratio - 1, max_velocity_ratio - 1, max_position_violation_rad, 0).
  double max_violation() const;
};

/// True when the model has any torque, velocity or position limit.
bool HasLimits(const dynamics::Model& model);

/// The dense check of the file comment. Never throws (a non-finite sample counts as a violation).
LimitsReport CheckLimits(const dynamics::Model& model, const Trajectory& trajectory,
                         const LimitCheckOptions& options = {});

/// The check's screen alone (the same spacing, `screen_stride` times the dense one): true when
/// a screen sample exceeds a limit beyond the tolerance or is not finite, i.e. the trajectory
/// breaks a limit (CheckLimits' dense pass fails it too but for an excess narrower than a screen
/// spacing that falls between its own samples). false proves nothing: the check must decide.
/// For a caller that only needs to know that a trajectory breaks its limits (the oracle, before
/// it holds them), at about a sixth of the check's cost. With screen_stride = 1 or a screen too
/// coarse to differ from the dense pass it samples densely.
bool ScreenShowsViolation(const dynamics::Model& model, const Trajectory& trajectory,
                          const LimitCheckOptions& options = {});

}  // namespace ecotraj::ocp
