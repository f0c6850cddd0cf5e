// The plan's limit check (learning/planner/plan_limits.h) and its repair by the constrained
// refine (refine.h): a plan that exceeds a torque limit is kLimitsViolated, still readable, and
// the oracle warm-started from it returns a trajectory that holds the limit.
#include "ecotraj/learning/planner/plan_limits.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ecotraj/learning/planner/refine.h"
#include "ecotraj/ocp/limits.h"
#include "tests/learning/planner/planner_fixture.h"

namespace ecotraj::learning {
namespace {

using testing::TestPlanner;
class PlanLimitsTest : public testing::PlannerFixture {};

const ocp::Task kTask{(Eigen::VectorXd(2) << -0.5, 0.3).finished(),
                      (Eigen::VectorXd(2) << 0.8, -0.6).finished(), 1.2};

TEST_F(PlanLimitsTest, APlanWithinTheLimitsStaysOk) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  ASSERT_EQ(nn.Plan(kTask), PlanStatus::kOk);
  EXPECT_FALSE(nn.result().limits.checked);
  EXPECT_EQ(CheckPlanLimits(nn.planner, &nn.ws), PlanStatus::kOk);
  EXPECT_TRUE(nn.result().limits.checked);
  EXPECT_TRUE(nn.result().limits.feasible);
  EXPECT_LT(nn.result().limits.max_torque_ratio, 1.0);
  EXPECT_GT(nn.result().limits.max_torque_ratio, 0.0);
  // The same check as the oracle's, on the returned trajectory.
  const ocp::LimitsReport direct =
      ocp::CheckLimits(robot_->model, *nn.Candidate(nn.result().returned));
  EXPECT_EQ(direct.max_torque_ratio, nn.result().limits.max_torque_ratio);
  // A new plan clears the report.
  ASSERT_EQ(nn.Plan(kTask), PlanStatus::kOk);
  EXPECT_FALSE(nn.result().limits.checked);
}

// A very short tf: the learned trajectory, like the cubic, needs more torque than the SCARA
// has (50 N m per joint).
TEST_F(PlanLimitsTest, AVeryShortMotionViolatesTheTorqueLimit) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  ocp::Task fast = kTask;
  fast.tf = 0.3;
  ASSERT_EQ(nn.Plan(fast), PlanStatus::kOk);
  EXPECT_EQ(CheckPlanLimits(nn.planner, &nn.ws), PlanStatus::kLimitsViolated);
  EXPECT_STREQ(ToString(PlanStatus::kLimitsViolated), "limits violated");
  EXPECT_GT(nn.result().limits.max_torque_ratio, 1.001);
  EXPECT_FALSE(nn.result().limits.feasible);
  ASSERT_FALSE(nn.result().limits.active.empty());
  EXPECT_TRUE(nn.result().limits.active[0].violated);
  EXPECT_TRUE(HoldsPlan(nn.result().status));
  EXPECT_NO_THROW(nn.Candidate(nn.result().returned));  // still readable
}

// The planner on a SCARA whose torque limits are 80 % of what the plan needs: violated, and
// the refine (oracle with limits, warm-started from the plan) repairs it.
TEST_F(PlanLimitsTest, RefineRepairsAViolatingPlan) {
  dynamics::Model model = robot_->model;
  {
    TestPlanner probe(Planner(robot_->model, *ensemble_));
    ASSERT_EQ(probe.Plan(kTask), PlanStatus::kOk);
    ASSERT_EQ(CheckPlanLimits(probe.planner, &probe.ws), PlanStatus::kOk);
    const double peak = probe.result().limits.max_torque_ratio;
    for (auto& l : model.limits) l.effort *= 0.8 * peak;
  }
  dynamics::Robot robot = *robot_;
  robot.model = model;
  TestPlanner nn(Planner(robot.model, *ensemble_));
  ASSERT_EQ(nn.Plan(kTask), PlanStatus::kOk);
  ASSERT_EQ(CheckPlanLimits(nn.planner, &nn.ws), PlanStatus::kLimitsViolated);
  EXPECT_NEAR(nn.result().limits.max_torque_ratio, 1.0 / 0.8, 1e-9);
  RefineOptions ro;
  ro.oracle.max_iterations = 50;
  ro.oracle.verify = false;
  const ocp::OracleSolution s = Refine(robot, nn.planner, &nn.ws, ro);
  EXPECT_TRUE(s.converged()) << ocp::ToString(s.status) << ": " << s.message;
  EXPECT_TRUE(s.limits.checked);
  EXPECT_TRUE(s.limits.feasible);
  EXPECT_LE(s.limits.max_torque_ratio, 1.001);
  EXPECT_GT(s.outer_iterations, 0);
  // With the limits off the refine goes to the unconstrained optimum, which exceeds them.
  ro.oracle.limits = false;
  const ocp::OracleSolution free = Refine(robot, nn.planner, &nn.ws, ro);
  EXPECT_FALSE(free.limits.checked);
  EXPECT_FALSE(ocp::CheckLimits(robot.model, *free.trajectory).feasible);
  EXPECT_LE(free.energy.energy_j, s.energy.energy_j);
}

TEST_F(PlanLimitsTest, LeavesAFailedPlanAlone) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  ocp::Task bad = kTask;
  bad.tf = -1.0;
  ASSERT_EQ(nn.Plan(bad), PlanStatus::kInvalidTask);
  EXPECT_EQ(CheckPlanLimits(nn.planner, &nn.ws), PlanStatus::kInvalidTask);
  EXPECT_FALSE(nn.result().limits.checked);
  EXPECT_EQ(CheckPlanLimits(nn.planner, nullptr), PlanStatus::kWrongWorkspace);
}

}  // namespace
}  // namespace ecotraj::learning
