// The energy score (learning/planner/energy_score.h): it converges to the adaptive evaluator's
// energy (ocp/energy.h) as the rule refines, and carries the potential energy exactly.
#include "ecotraj/learning/planner/energy_score.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/residual_spline.h"
#include "tests/common/tasks.h"
#include "tests/learning/planner/planner_fixture.h"

namespace ecotraj::learning {
namespace {

using testing::TestPlanner;
class EnergyScoreTest : public testing::PlannerFixture {};

// The score (the energy identity under the oracle's quadrature rule) converges to the adaptive
// evaluator's energy (ocp/energy.h) as the resolution grows, for residual and naive models.
TEST_F(EnergyScoreTest, ScoresConvergeToTheAdaptiveEnergy) {
  for (int intervals : {4, 64}) {
    PlannerOptions o;
    o.score_intervals = intervals;
    o.float32 = false;  // the quadrature's convergence, not the layers' rounding
    TestPlanner nn(Planner(robot_->model, *ensemble_, o));
    TestPlanner gp(Planner(robot_->model, *gp_, o));
    TestPlanner naive(Planner(robot_->model, *naive_, o));
    EXPECT_EQ(nn.planner.score().num_nodes(), 8 * intervals);
    EXPECT_NEAR(nn.planner.score().weights().sum(), 1.0, 1e-14);
    for (const ocp::Task& task : Tasks(10, 1.0, 14)) {
      for (TestPlanner* p : {&nn, &gp, &naive}) {
        ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
        const ocp::EnergyReport prior =
            ocp::EvaluateEnergy(robot_->model, ocp::ResidualSplineTrajectory(task, 5, 1));
        EXPECT_NEAR(p->result().prior_energy_j, prior.energy_j, 1e-8 * std::abs(prior.energy_j));
        for (int c = 0; c < p->planner.num_candidates(); ++c) {
          const std::unique_ptr<ocp::Trajectory> traj = p->Candidate(c);
          const ocp::EnergyReport e = ocp::EvaluateEnergy(robot_->model, *traj);
          ASSERT_TRUE(e.converged);
          const double err = std::abs(p->result().energies(c) - e.energy_j);
          EXPECT_LE(err, (intervals == 64 ? 1e-5 : 1e-1) * std::abs(e.energy_j));
        }
      }
    }
  }
}

// The same on the UR5e, where gravity does work (the SCARA's is horizontal): the potential
// energy difference stands in for int v^T g dt, for residual models (ends at q0, qf) and naive
// ones (ends anywhere). Seeded random weights; the naive members predict about q = 0.
TEST(EnergyScoreGravityTest, ScoresIncludeThePotentialEnergyExactly) {
  const dynamics::Robot ur5e = dynamics::LoadRobot("ur5e");
  const int n = ur5e.model.nv();
  for (TargetKind kind : {TargetKind::kResidual, TargetKind::kNaive}) {
    NnEnsemble e;
    e.robot = "ur5e";
    for (int m = 0; m < 2; ++m) {
      ResidualNetwork net(kind, n, {8, 8});
      net.parameters = net.mlp().InitialParameters(m + 1);
      e.members.push_back(net);
    }
    PlannerOptions o;
    o.score_intervals = 64;
    o.polish_intervals = 0;                    // the polish on the same rule
    o.float32 = false;                         // the quadrature, not the layers' rounding
    TestPlanner p(Planner(ur5e.model, e, o));  // throws if the model were refused
    test::TaskSampler tasks(n, -2.0, 2.0, 1.0, 3.0, 31);
    for (int k = 0; k < 10; ++k) {
      const ocp::Task task = tasks.Next();
      ASSERT_EQ(p.Plan(task), PlanStatus::kOk);
      const ocp::EnergyReport prior =
          ocp::EvaluateEnergy(ur5e.model, ocp::ResidualSplineTrajectory(task, 5, 1));
      EXPECT_NEAR(p.result().prior_energy_j, prior.energy_j, 1e-8 * std::abs(prior.energy_j));
      if (kind == TargetKind::kResidual) {
        ASSERT_EQ(p.result().returned, Planner::kPolished) << "task " << k;
        const ocp::EnergyReport ep =
            ocp::EvaluateEnergy(ur5e.model, *p.Candidate(Planner::kPolished));
        EXPECT_NEAR(p.result().energy_j, ep.energy_j, 1e-6 * std::abs(ep.energy_j));
      }
      for (int c = 0; c < p.planner.num_candidates(); ++c) {
        const ocp::EnergyReport ec = ocp::EvaluateEnergy(ur5e.model, *p.Candidate(c));
        ASSERT_TRUE(ec.converged);
        EXPECT_NEAR(p.result().energies(c), ec.energy_j, 1e-6 * std::abs(ec.energy_j))
            << TargetKindName(kind) << " task " << k << " candidate " << c;
      }
    }
  }
}

}  // namespace
}  // namespace ecotraj::learning
