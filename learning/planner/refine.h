// The refine step (beyond the paper; not real-time): the oracle (ocp/min_energy_problem.h)
// warm-started from a plan's returned trajectory (the polished one, or the best candidate), so
// a few Levenberg-Marquardt iterations move it toward the optimum of the same task. It runs
// Ceres and allocates. The oracle holds the robot's joint limits (OracleOptions::limits, on by
// default), so a plan that exceeds them (PlanStatus::kLimitsViolated, plan_limits.h) is
// repaired when the returned solution's limits report is feasible. The oracle's problem is kept
// in the workspace (PlannerWorkspace::refine, ocp::OracleWorkspace) from the first refine on, so
// later refines on the same workspace only re-target it.
#pragma once

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::learning {

struct RefineOptions {
  RefineOptions() { oracle.max_iterations = 10; }
  /// The oracle's settings; its budgets max_iterations (10 by default here; per Ceres solve,
  /// i.e. per outer iteration of the limits' loop) and max_solver_time_s (all solves) stop the
  /// warm-started solve, whichever is met first. oracle.prior_energy = false skips the prior's
  /// energy quadrature (about a tenth of a UR5e refine; prior_energy and saving() then stay
  /// zero), for callers that have the prior's energy from the plan.
  ocp::OracleOptions oracle;
};

/// Refines the last plan on ws. Throws InvalidArgument when ws holds no successful plan of
/// `planner`, when `robot` is not the planner's robot, or for invalid oracle options.
ocp::OracleSolution Refine(const dynamics::Robot& robot, const Planner& planner,
                           PlannerWorkspace* ws, const RefineOptions& options = {});

}  // namespace ecotraj::learning
