// The joint-limit check of a plan: the returned trajectory (polished or best candidate) checked
// densely against the robot's torque, velocity and position limits by the same function the
// oracle uses (ocp/limits.h: ocp::CheckLimits, 0.1 % tolerance). Outside the real-time path
// (Plan stays allocation-free; this evaluates the trajectory at the check's screen or dense
// samples, in batches, and allocates).
//
//     if (planner.Plan(task, &ws) == PlanStatus::kOk &&
//         CheckPlanLimits(planner, &ws) == PlanStatus::kLimitsViolated) {
//       // ws.result.limits says which limit; Refine (refine.h), whose oracle holds the limits,
//       // may repair it.
//     }
#pragma once

#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/ocp/limits.h"

namespace ecotraj::learning {

/// Checks the last plan on ws when it succeeded (status kOk): writes ws->result.limits and sets
/// ws->result.status to kLimitsViolated when a limit is exceeded beyond the tolerance. Returns
/// ws->result.status (unchanged for a plan that did not succeed or a wrong workspace).
PlanStatus CheckPlanLimits(const Planner& planner, PlannerWorkspace* ws,
                           const ocp::LimitCheckOptions& options = {});

}  // namespace ecotraj::learning
