// What Planner::Plan returns (a status) and writes into the workspace (a PlanResult).
//
// Plan never throws: bad tasks and numerical failures are statuses. Energies are scores
// (energy_score.h) in J; times in s; angles in rad.
#pragma once

#include <Eigen/Core>

#include "ecotraj/ocp/limits.h"

namespace ecotraj::learning {

enum class PlanStatus {
  kOk,
  kInvalidTask,       ///< sizes, NaN, tf <= 0, a joint outside its limits, or tf too long for
                      ///< the output capacity (Planner::DescribeInvalidTask says which)
  kNumericalFailure,  ///< a non-finite prediction or energy
  kWrongWorkspace,    ///< the workspace was not made for this planner (or a copy of it)
  /// The returned trajectory exceeds a joint limit (set by CheckPlanLimits, plan_limits.h, not
  /// by Plan; PlanResult::limits says which): a trajectory not to send to the robot unless
  /// Refine (refine.h) repairs it.
  kLimitsViolated,
};

inline const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kInvalidTask:
      return "invalid task";
    case PlanStatus::kNumericalFailure:
      return "numerical failure";
    case PlanStatus::kWrongWorkspace:
      return "wrong workspace";
    case PlanStatus::kLimitsViolated:
      return "limits violated";
  }
  return "unknown";
}

/// True when the workspace holds a plan whose trajectories can be read (candidate_trajectory.h,
/// refine.h): kOk, or kLimitsViolated (a plan made, then found to exceed a limit).
inline bool HoldsPlan(PlanStatus status) {
  return status == PlanStatus::kOk || status == PlanStatus::kLimitsViolated;
}

struct PlanResult {
  PlanStatus status = PlanStatus::kInvalidTask;  ///< of the last Plan (kInvalidTask before any)
  int best = -1;                  ///< index of the lowest-score candidate (0 = the mean)
  Eigen::VectorXd energies;       ///< score of every candidate, J
  double candidate_energy_j = 0;  ///< score of the best candidate (the paper's planner)
  /// What Plan returns: the best candidate, or its polished version when that scores lower
  /// (then returned == Planner::kPolished; polish.h).
  int returned = -1;
  /// Score of the returned trajectory, on the polish's rule when the plan is polished
  /// (PlannerOptions::polish_intervals; Planner::polishes()), else on the score's rule.
  double energy_j = 0.0;
  /// The best candidate's score on the rule of energy_j (candidate_energy_j when the two rules
  /// are one): what the polish starts from, so energy_j <= unpolished_energy_j.
  double unpolished_energy_j = 0.0;
  double mean_energy_j = 0.0;   ///< score of the mean (candidate 0)
  double prior_energy_j = 0.0;  ///< score of the cubic prior
  double saving = 0.0;          ///< (prior - energy_j) / |prior|
  double uncertainty = 0.0;     ///< RMS of the standard deviation over nodes and joints, rad
  double boundary_error = 0.0;  ///< max of |q(0)-q0|, |q(tf)-qf|, |v(0)|, |v(tf)| (returned)
  double plan_time_s = 0.0;     ///< wall time of Plan()
  /// The dense limit check of the returned trajectory, made by CheckPlanLimits (plan_limits.h)
  /// after Plan; Plan resets limits.checked to false (and allocates nothing for it).
  ocp::LimitsReport limits;
  Eigen::VectorXd node_t;    ///< the score nodes, s
  Eigen::MatrixXd node_std;  ///< n x nodes: the regressor's standard deviation there, rad
  /// With PlannerOptions::output_rate_hz > 0: `points` samples of the returned trajectory at
  /// t = k / rate (the last exactly at tf) in the first `points` entries / columns of t and the
  /// n x capacity matrices q (rad), v (rad/s), a (rad/s^2).
  int points = 0;
  Eigen::VectorXd t;
  Eigen::MatrixXd q, v, a;
};

}  // namespace ecotraj::learning
