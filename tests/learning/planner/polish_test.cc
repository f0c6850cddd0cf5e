// The polish (learning/planner/polish.h): its gradient is the score's derivative, and the
// returned trajectory never scores above the best candidate.
#include "ecotraj/learning/planner/polish.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/common/tasks.h"
#include "tests/learning/planner/planner_fixture.h"

namespace ecotraj::learning {
namespace {

using testing::TestPlanner;
class PolishTest : public testing::PlannerFixture {};

// Three residual networks of 8-8 for the UR5e (n joints) with seeded initial weights.
NnEnsemble SeededUr5eEnsemble(int n, int first_seed) {
  NnEnsemble e;
  e.robot = "ur5e";
  for (int m = 0; m < 3; ++m) {
    ResidualNetwork net(TargetKind::kResidual, n, {8, 8});
    net.parameters = net.mlp().InitialParameters(first_seed + m);
    e.members.push_back(net);
  }
  return e;
}

// The polish's gradient (the analytic derivative of the energy score over its directions)
// against central differences of the score, on the UR5e (gravity, Coulomb and viscous friction)
// with seeded random ensembles, with and without the other candidates as directions.
TEST(PolishGradientTest, GradientMatchesCentralDifferences) {
  const dynamics::Robot ur5e = dynamics::LoadRobot("ur5e");
  const int n = ur5e.model.nv();
  const NnEnsemble e = SeededUr5eEnsemble(n, 1);
  for (bool span : {false, true}) {
    PlannerOptions o;
    o.polish_candidates = span;
    TestPlanner p(Planner(ur5e.model, e, o));  // throws if the model were refused
    EXPECT_EQ(p.planner.polish_directions().size(), n + (span ? 3 : 0) + o.polish_basis * n);
    test::TaskSampler tasks(n, -2.0, 2.0, 1.0, 3.0, 37);
    for (int k = 0; k < 20; ++k) {
      const ocp::Task task = tasks.Next();
      ASSERT_EQ(p.Plan(task), PlanStatus::kOk);
      const Eigen::VectorXd g = PolishGradient(p.planner, &p.ws);
      ASSERT_EQ(g.size(), p.planner.polish_directions().size());
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(g.size());
      EXPECT_DOUBLE_EQ(ScorePolishCombination(p.planner, &p.ws, zero),
                       p.result().unpolished_energy_j);
      for (int j = 0; j < g.size(); ++j) {
        const double h = 1e-5;
        Eigen::VectorXd xp = zero, xm = zero;
        xp(j) = h;
        xm(j) = -h;
        const double numeric = (ScorePolishCombination(p.planner, &p.ws, xp) -
                                ScorePolishCombination(p.planner, &p.ws, xm)) /
                               (2 * h);
        EXPECT_NEAR(g(j), numeric, 1e-5 * (1.0 + std::abs(numeric) + g.lpNorm<Eigen::Infinity>()))
            << "task " << k << " direction " << j;
      }
    }
    EXPECT_TRUE(std::isnan(ScorePolishCombination(p.planner, &p.ws, Eigen::VectorXd::Zero(3))));
  }
}

// The chord steps' gradient (the first Gauss-Newton model's Jacobian, the current torques): at
// x = 0 the gradient itself; away from it, off the score's derivative (central differences) by
// O(|x|), the Jacobian's change. Seeded random UR5e ensembles, with and without the span.
TEST(PolishGradientTest, ChordGradientIsTheGradientToFirstOrder) {
  const dynamics::Robot ur5e = dynamics::LoadRobot("ur5e");
  const int n = ur5e.model.nv();
  const NnEnsemble e = SeededUr5eEnsemble(n, 11);
  for (bool span : {false, true}) {
    PlannerOptions o;
    o.polish_candidates = span;
    TestPlanner p(Planner(ur5e.model, e, o));
    test::TaskSampler tasks(n, -2.0, 2.0, 1.0, 3.0, 41);
    for (int k = 0; k < 10; ++k) {
      const ocp::Task task = tasks.Next();
      ASSERT_EQ(p.Plan(task), PlanStatus::kOk);
      const Eigen::VectorXd g = PolishGradient(p.planner, &p.ws);
      const int m = static_cast<int>(g.size());
      const Eigen::VectorXd at_zero =
          PolishChordGradient(p.planner, &p.ws, Eigen::VectorXd::Zero(m));
      ASSERT_EQ(at_zero.size(), m);
      EXPECT_LE((at_zero - g).lpNorm<Eigen::Infinity>(),
                1e-10 * (1.0 + g.lpNorm<Eigen::Infinity>()))
          << "task " << k;
      // Off zero: the error against central differences shrinks with |x| (a direction of
      // moderate size: 0.2 of each coefficient's unit, random signs).
      Eigen::VectorXd dir = Eigen::VectorXd::Zero(m);
      for (int j = 0; j < m; ++j) dir(j) = ((j * 7 + k) % 3 - 1) * 0.2;
      double error[2];
      for (int s = 0; s < 2; ++s) {
        const Eigen::VectorXd x = (s == 0 ? 1.0 : 0.01) * dir;
        const Eigen::VectorXd chord = PolishChordGradient(p.planner, &p.ws, x);
        double worst = 0.0;
        for (int j = 0; j < m; ++j) {
          const double h = 1e-5;
          Eigen::VectorXd xp = x, xm = x;
          xp(j) += h;
          xm(j) -= h;
          const double numeric = (ScorePolishCombination(p.planner, &p.ws, xp) -
                                  ScorePolishCombination(p.planner, &p.ws, xm)) /
                                 (2 * h);
          worst = std::max(worst, std::abs(chord(j) - numeric));
        }
        error[s] = worst / (1.0 + g.lpNorm<Eigen::Infinity>());
      }
      EXPECT_GT(error[0], 1e-6) << "task " << k << ": the Jacobian does change with x";
      EXPECT_LE(error[1], 0.05 * error[0] + 1e-7) << "task " << k;
    }
    EXPECT_EQ(PolishChordGradient(p.planner, &p.ws, Eigen::VectorXd::Zero(3)).size(), 0);
  }
}

// One polish step is the same plan with or without relinearizing (only later steps differ);
// with more steps the chord steps still never score above the best candidate.
TEST_F(PolishTest, ChordStepsFollowTheFirstFullStep) {
  PlannerOptions chord, full;
  chord.polish_iterations = full.polish_iterations = 1;
  full.polish_relinearize = true;
  TestPlanner a(Planner(robot_->model, *ensemble_, chord)),
      b(Planner(robot_->model, *ensemble_, full));
  chord.polish_iterations = 6;
  TestPlanner many(Planner(robot_->model, *ensemble_, chord));
  int polished = 0;
  for (const ocp::Task& task : Tasks(20, 1.0, 43)) {
    ASSERT_EQ(a.Plan(task), PlanStatus::kOk);
    ASSERT_EQ(b.Plan(task), PlanStatus::kOk);
    ASSERT_EQ(many.Plan(task), PlanStatus::kOk);
    EXPECT_EQ(a.result().energy_j, b.result().energy_j);
    EXPECT_LE(many.result().energy_j, a.result().energy_j);
    EXPECT_LE(many.result().energy_j, many.result().unpolished_energy_j);
    polished += many.result().energy_j < a.result().energy_j;
  }
  EXPECT_GT(polished, 0) << "the chord steps never improved on the first step";
}

TEST_F(PolishTest, NeverScoresAboveTheBestCandidateAndCanBeTurnedOff) {
  PlannerOptions o;
  o.samples = 5;
  o.polish_candidates = true;  // every direction
  PlannerOptions off = o;
  off.polish_iterations = 0;
  TestPlanner nn(Planner(robot_->model, *ensemble_, o)), gp(Planner(robot_->model, *gp_, o));
  TestPlanner nn_off(Planner(robot_->model, *ensemble_, off)),
      gp_off(Planner(robot_->model, *gp_, off));
  int polished = 0, plans = 0;
  for (double spread : {1.0, 3.0}) {
    for (const ocp::Task& task : Tasks(40, spread, 29)) {
      for (auto [p, q] : {std::pair{&nn, &nn_off}, std::pair{&gp, &gp_off}}) {
        ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
        ASSERT_EQ(q->Plan(task), PlanStatus::kOk);
        const PlanResult& r = p->result();
        // Without the polish the result is the best candidate, as in the paper.
        EXPECT_EQ(q->result().returned, q->result().best);
        EXPECT_EQ(q->result().energy_j, r.candidate_energy_j);
        EXPECT_LE(r.energy_j, r.unpolished_energy_j);
        EXPECT_LE(r.boundary_error, 1e-12);
        ++plans;
        if (r.returned == Planner::kPolished) ++polished;
      }
    }
  }
  // It helps on most tasks (a step that does not lower the score is not taken).
  EXPECT_GT(polished, plans / 2);
}

// The polish's own rule (PlannerOptions::polish_intervals): candidates are ranked on the score's
// rule exactly as without it, the best one is scored on the polish's rule as a planner on that
// rule scores it, and polish_intervals = 0 (or the score's own count) keeps one rule.
TEST_F(PolishTest, ItsOwnRuleScoresTheBestCandidateAsThatRuleDoes) {
  PlannerOptions own;
  own.samples = 5;
  own.score_intervals = 4;
  own.polish_intervals = 8;
  PlannerOptions coarse = own, fine = own, one = own;
  coarse.polish_iterations = fine.polish_iterations = 0;
  fine.score_intervals = 8;
  one.polish_intervals = 0;
  for (bool gp : {false, true}) {
    const auto make = [&](const PlannerOptions& o) {
      return gp ? Planner(robot_->model, *gp_, o) : Planner(robot_->model, *ensemble_, o);
    };
    TestPlanner p(make(own)), c(make(coarse)), f(make(fine)), u(make(one));
    EXPECT_EQ(p.planner.polish_column(), p.planner.score().num_nodes() + 2);
    EXPECT_EQ(p.planner.polish_score().num_nodes(), 64);
    EXPECT_EQ(u.planner.polish_column(), 0);
    int polished = 0;
    for (const ocp::Task& task : Tasks(30, 2.0, 47)) {
      for (TestPlanner* t : {&p, &c, &f, &u}) ASSERT_EQ(t->Plan(task), PlanStatus::kOk);
      const PlanResult& r = p.result();
      EXPECT_EQ(r.energies, c.result().energies);
      EXPECT_EQ(r.best, c.result().best);
      EXPECT_EQ(r.candidate_energy_j, c.result().candidate_energy_j);
      const double on_fine = f.result().energies(r.best);
      EXPECT_NEAR(r.unpolished_energy_j, on_fine, 1e-12 * std::abs(on_fine)) << gp;
      EXPECT_LE(r.energy_j, r.unpolished_energy_j);
      if (r.returned == Planner::kPolished) ++polished;
      EXPECT_EQ(u.result().unpolished_energy_j, u.result().candidate_energy_j);
      EXPECT_LE(u.result().energy_j, u.result().candidate_energy_j);
    }
    EXPECT_GT(polished, 15) << gp;
  }
}

// The test hooks leave the plan as it was: the polished trajectory evaluates the same after them.
TEST_F(PolishTest, DiagnosticsKeepThePlan) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  for (const ocp::Task& task : Tasks(10, 1.0, 43)) {
    ASSERT_EQ(nn.Plan(task), PlanStatus::kOk);
    if (nn.result().returned != Planner::kPolished) continue;
    const double t = 0.4 * task.tf;
    Eigen::MatrixXd q(2, 1), v(2, 1), a(2, 1), q2(2, 1), v2(2, 1), a2(2, 1);
    nn.Evaluate(Planner::kPolished, &t, 1, q, v, a);
    const PlanResult before = nn.result();
    PolishGradient(nn.planner, &nn.ws);
    ScorePolishCombination(nn.planner, &nn.ws,
                           Eigen::VectorXd::Ones(nn.planner.polish_directions().size()));
    nn.Evaluate(Planner::kPolished, &t, 1, q2, v2, a2);
    EXPECT_EQ(q, q2);
    EXPECT_EQ(a, a2);
    EXPECT_EQ(nn.result().energy_j, before.energy_j);
  }
  // A naive model is not polished; the hooks say so.
  TestPlanner naive(Planner(robot_->model, *naive_));
  ASSERT_EQ(naive.Plan(Tasks(1, 1.0, 44).front()), PlanStatus::kOk);
  EXPECT_NE(naive.result().returned, Planner::kPolished);
  EXPECT_EQ(PolishGradient(naive.planner, &naive.ws).size(), 0);
  EXPECT_TRUE(std::isnan(ScorePolishCombination(
      naive.planner, &naive.ws, Eigen::VectorXd::Zero(naive.planner.polish_directions().size()))));
}

}  // namespace
}  // namespace ecotraj::learning
