// Plan() allocates nothing after construction (NN ensemble and GP, with output sampling). malloc
// itself is interposed (glibc), so Eigen's aligned_malloc and operator new are both counted.
#include <gtest/gtest.h>

#include <cstddef>

#include "dynamics/robot_loader.h"
#include "learning/planner.h"
#include "tests/learning/synthetic_residuals.h"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
}
namespace {
thread_local long g_allocations = 0;
}
extern "C" void* malloc(std::size_t size) {
  ++g_allocations;
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t count, std::size_t size) {
  ++g_allocations;
  return __libc_calloc(count, size);
}
extern "C" void* realloc(void* p, std::size_t size) {
  ++g_allocations;
  return __libc_realloc(p, size);
}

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
  Planner planners[2] = {Planner(robot.model, ensemble, o), Planner(robot.model, gp, o)};
  const ocp::Task tasks[2] = {{(Eigen::VectorXd(2) << 0.1, -0.4).finished(),
                               (Eigen::VectorXd(2) << 0.9, 0.5).finished(), 1.3},
                              {(Eigen::VectorXd(2) << -0.7, 0.2).finished(),
                               (Eigen::VectorXd(2) << 0.3, 0.8).finished(), 3.1}};
  ocp::Task bad = tasks[0];
  bad.tf = -1.0;
  for (Planner& p : planners) {
    ASSERT_EQ(p.Plan(tasks[0]), PlanStatus::kOk);
    const long before = g_allocations;
    for (int k = 0; k < 5; ++k) {
      EXPECT_EQ(p.Plan(tasks[k % 2]), PlanStatus::kOk);
      EXPECT_EQ(p.Plan(bad), PlanStatus::kInvalidTask);
    }
    EXPECT_EQ(g_allocations - before, 0);
    ASSERT_EQ(p.Plan(tasks[1]), PlanStatus::kOk);
    EXPECT_EQ(p.result().points, 311);
  }
}

}  // namespace
}  // namespace ecotraj::learning
