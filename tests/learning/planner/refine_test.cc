// The refine step (learning/planner/refine.h): the oracle warm-started from the plan.
#include "ecotraj/learning/planner/refine.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/energy.h"
#include "tests/learning/planner/planner_fixture.h"

namespace ecotraj::learning {
namespace {

using testing::TestPlanner;
class RefineTest : public testing::PlannerFixture {};

TEST_F(RefineTest, LowersTheEnergyTowardTheOracle) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  const ocp::Task task{(Eigen::VectorXd(2) << -0.5, 0.3).finished(),
                       (Eigen::VectorXd(2) << 0.8, -0.6).finished(), 1.2};
  ASSERT_EQ(nn.Plan(task), PlanStatus::kOk);
  const double candidate =
      ocp::EvaluateEnergy(robot_->model, *nn.Candidate(nn.result().best)).energy_j;
  RefineOptions ro;
  ro.oracle.max_iterations = 50;
  ro.oracle.verify = false;
  const ocp::OracleSolution refined = Refine(*robot_, nn.planner, &nn.ws, ro);
  ocp::OracleOptions oo;
  oo.verify = false;
  const ocp::OracleSolution optimum = ocp::MinEnergyOracle(*robot_, oo).Solve(task);
  ASSERT_TRUE(optimum.converged());
  EXPECT_LE(refined.energy.energy_j, candidate);
  EXPECT_NEAR(refined.energy.energy_j, optimum.energy.energy_j,
              1e-6 * std::abs(optimum.energy.energy_j));
}

// The budget is the oracle's own: the default stops after 10 iterations.
TEST_F(RefineTest, TheBudgetIsTheOraclesIterationLimit) {
  EXPECT_EQ(RefineOptions().oracle.max_iterations, 10);
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  ASSERT_EQ(nn.Plan(Tasks(1, 1.0, 47).front()), PlanStatus::kOk);
  RefineOptions ro;
  ro.oracle.verify = false;
  for (int budget : {1, 3}) {
    ro.oracle.max_iterations = budget;
    EXPECT_LE(Refine(*robot_, nn.planner, &nn.ws, ro).iterations, budget);
  }
}

TEST_F(RefineTest, RefusesAWorkspaceWithoutAPlanAndAnotherRobot) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  EXPECT_THROW(Refine(*robot_, nn.planner, &nn.ws), InvalidArgument);
  ASSERT_EQ(nn.Plan(Tasks(1, 1.0, 48).front()), PlanStatus::kOk);
  EXPECT_THROW(Refine(dynamics::LoadRobot("pendulum"), nn.planner, &nn.ws), InvalidArgument);
}

}  // namespace
}  // namespace ecotraj::learning
