#include "ecotraj/learning/planner/refine.h"

#include <algorithm>
#include <memory>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"

namespace ecotraj::learning {

ocp::OracleSolution Refine(const dynamics::Robot& robot, const Planner& planner,
                           PlannerWorkspace* ws, const RefineOptions& options) {
  if (robot.model.name != planner.model().name || robot.model.nv() != planner.model().nv()) {
    throw InvalidArgument("Refine: the robot is the " + robot.model.name + ", the planner's the " +
                          planner.model().name);
  }
  if (ws == nullptr || ws->owner != &planner.predictor() || !HoldsPlan(ws->result.status)) {
    throw InvalidArgument("Refine: the workspace holds no successful plan of this planner");
  }
  const ocp::MinEnergyOracle oracle(robot, options.oracle);
  const PlanResult& r = ws->result;
  const std::unique_ptr<ocp::Trajectory> warm = CandidateTrajectory(
      planner, ws, r.returned == Planner::kPolished ? Planner::kPolished : std::max(0, r.best));
  if (!ws->refine) ws->refine = std::make_unique<ocp::OracleWorkspace>();
  return oracle.Solve(ws->task, *warm, ws->refine.get());
}

}  // namespace ecotraj::learning
