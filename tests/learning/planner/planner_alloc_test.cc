// Plan() allocates nothing once the planner and its workspace are made (NN ensemble and GP,
// with output sampling and the polish), counted by tests/allocation_counter.h.
#include <gtest/gtest.h>

#include <cstddef>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/learning/planner/planner.h"
#include "tests/allocation_counter.h"
#include "tests/learning/synthetic_residuals.h"

namespace ecotraj::learning {
namespace {

TEST(PlannerAllocation, PlanAllocatesNothing) {
  const dynamics::Robot robot = dynamics::LoadRobot("scara");
  ResidualDataset data = testing::SyntheticResiduals(20, 3);
  data.robot = "scara";
  NnTrainOptions nn;
  nn.max_iterations = 20;
  NnEnsemble ensemble;
  TrainEnsemble(&ensemble, TargetKind::kResidual, {16, 16}, 3, data, ResidualDataset{}, nn, 1);
  GpTrainOptions gpo;
  gpo.inducing = 30;
  gpo.max_iterations = 3;
  GpRegressor gp;
  TrainGp(&gp, TargetKind::kResidual, data, data.Subset({0, 1, 2}), gpo);
  PlannerOptions o;
  o.output_rate_hz = 100.0;
  o.max_duration_s = 4.0;
  o.samples = 10;
  o.float32 = false;
  PlannerOptions f = o;
  f.float32 = true;
  const Planner planners[3] = {Planner(robot.model, ensemble, o), Planner(robot.model, gp, o),
                               Planner(robot.model, ensemble, f)};
  const ocp::Task tasks[2] = {{(Eigen::VectorXd(2) << 0.1, -0.4).finished(),
                               (Eigen::VectorXd(2) << 0.9, 0.5).finished(), 1.3},
                              {(Eigen::VectorXd(2) << -0.7, 0.2).finished(),
                               (Eigen::VectorXd(2) << 0.3, 0.8).finished(), 3.1}};
  ocp::Task bad = tasks[0];
  bad.tf = -1.0;
  for (const Planner& p : planners) {
    PlannerWorkspace ws(p);
    ASSERT_EQ(p.Plan(tasks[0], &ws), PlanStatus::kOk);
    const long before = g_allocations;
    int polished = 0;
    for (int k = 0; k < 5; ++k) {
      EXPECT_EQ(p.Plan(tasks[k % 2], &ws), PlanStatus::kOk);
      if (ws.result.returned == Planner::kPolished) ++polished;
      EXPECT_EQ(p.Plan(bad, &ws), PlanStatus::kInvalidTask);
    }
    EXPECT_EQ(g_allocations - before, 0);
    EXPECT_GT(polished, 0);  // the polish path ran
    ASSERT_EQ(p.Plan(tasks[1], &ws), PlanStatus::kOk);
    EXPECT_EQ(ws.result.points, 311);
  }
}

}  // namespace
}  // namespace ecotraj::learning
