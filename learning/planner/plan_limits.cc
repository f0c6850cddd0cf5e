#include "ecotraj/learning/planner/plan_limits.h"

#include "ecotraj/learning/planner/candidate_trajectory.h"

namespace ecotraj::learning {

PlanStatus CheckPlanLimits(const Planner& planner, PlannerWorkspace* ws,
                           const ocp::LimitCheckOptions& options) {
  if (ws == nullptr) return PlanStatus::kWrongWorkspace;
  if (ws->owner != &planner.predictor() || ws->result.status != PlanStatus::kOk) {
    return ws->owner != &planner.predictor() ? PlanStatus::kWrongWorkspace : ws->result.status;
  }
  // The check evaluates its times in batches (Trajectory::EvaluateMany): one pass of the
  // regressor per batch of the planner's capacity.
  ws->result.limits = ocp::CheckLimits(
      planner.model(), *CandidateTrajectory(planner, ws, ws->result.returned), options);
  if (!ws->result.limits.feasible) ws->result.status = PlanStatus::kLimitsViolated;
  return ws->result.status;
}

}  // namespace ecotraj::learning
