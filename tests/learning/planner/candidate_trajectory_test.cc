// The candidates as trajectories (learning/planner/candidate_trajectory.h): velocity and
// acceleration are the time derivatives of position, and the view refuses what it cannot show.
#include "ecotraj/learning/planner/candidate_trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "tests/learning/planner/planner_fixture.h"

namespace ecotraj::learning {
namespace {

using testing::TestPlanner;
class CandidateTrajectoryTest : public testing::PlannerFixture {};

// Velocity and acceleration are the time derivatives of position (central differences).
TEST_F(CandidateTrajectoryTest, DerivativesMatchFiniteDifferences) {
  PlannerOptions o;
  o.samples = 3;
  o.float32 = false;  // differences at h = 1e-5 need double layers
  TestPlanner gp(Planner(robot_->model, *gp_, o));
  TestPlanner nn(Planner(robot_->model, *ensemble_, o));
  TestPlanner naive(Planner(robot_->model, *naive_, o));
  const double h = 1e-5;
  for (const ocp::Task& task : Tasks(10, 2.0, 15)) {
    for (TestPlanner* p : {&nn, &gp, &naive}) {
      ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
      for (int c = 0; c < p->planner.num_candidates(); ++c) {
        for (double xi : {0.13, 0.5, 0.91}) {
          const double t[3] = {xi * task.tf - h, xi * task.tf, xi * task.tf + h};
          Eigen::MatrixXd q(2, 3), v(2, 3), a(2, 3);
          p->Evaluate(c, t, 3, q, v, a);
          const Eigen::VectorXd fv = (q.col(2) - q.col(0)) / (2 * h);
          const Eigen::VectorXd fa = (v.col(2) - v.col(0)) / (2 * h);
          EXPECT_LE((fv - v.col(1)).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + v.col(1).norm()));
          EXPECT_LE((fa - a.col(1)).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + a.col(1).norm()));
        }
      }
    }
  }
}

// The view evaluates the same trajectory as EvaluateCandidate, and does not change the result.
TEST_F(CandidateTrajectoryTest, ViewEvaluatesTheCandidateAndKeepsTheResult) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  const ocp::Task task = Tasks(1, 1.0, 41).front();
  ASSERT_EQ(nn.Plan(task), PlanStatus::kOk);
  const PlanResult before = nn.result();
  for (int c : {nn.result().returned, 0, 2}) {
    const std::unique_ptr<ocp::Trajectory> view = nn.Candidate(c);
    EXPECT_EQ(view->nv(), 2);
    EXPECT_EQ(view->tf(), task.tf);
    Eigen::VectorXd q(2), v(2), a(2);
    view->Evaluate(0.3 * task.tf, q, v, a);
    Eigen::MatrixXd q2(2, 1), v2(2, 1), a2(2, 1);
    const double t = 0.3 * task.tf;
    nn.Evaluate(c, &t, 1, q2, v2, a2);
    EXPECT_EQ(q, q2.col(0));
    EXPECT_EQ(v, v2.col(0));
    EXPECT_EQ(a, a2.col(0));
  }
  EXPECT_EQ(nn.result().energies, before.energies);
  EXPECT_EQ(nn.result().returned, before.returned);
}

// EvaluateMany (one batch per workspace capacity) gives what Evaluate gives at each time, for
// more times than one batch holds, for the returned, polished and plain candidates.
TEST_F(CandidateTrajectoryTest, BatchedEvaluationMatchesPointwise) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  std::mt19937 rng(7);
  for (const ocp::Task& task : Tasks(5, 1.5, 43)) {
    ASSERT_EQ(nn.Plan(task), PlanStatus::kOk);
    for (int c : {nn.result().returned, 0, 1}) {
      const std::unique_ptr<ocp::Trajectory> view = nn.Candidate(c);
      const int count = 2 * nn.planner.capacity() + 3;
      std::uniform_real_distribution<double> time(0.0, task.tf);
      std::vector<double> t(count);
      for (double& x : t) x = time(rng);
      t[0] = 0.0;
      t[count - 1] = task.tf;
      Eigen::MatrixXd q(2, count), v(2, count), a(2, count);
      view->EvaluateMany(t.data(), count, q, v, a);
      Eigen::VectorXd qg(2), vg(2), ag(2);
      for (int g = 0; g < count; ++g) {
        view->Evaluate(t[g], qg, vg, ag);
        EXPECT_LE((q.col(g) - qg).cwiseAbs().maxCoeff(), 1e-12) << "t = " << t[g];
        EXPECT_LE((v.col(g) - vg).cwiseAbs().maxCoeff(), 1e-11 * (1.0 + vg.norm()));
        EXPECT_LE((a.col(g) - ag).cwiseAbs().maxCoeff(), 1e-10 * (1.0 + ag.norm()));
      }
    }
  }
}

// EvaluatePositions (the network's value blocks alone) gives EvaluateMany's q, for the NN
// (double and float32 layers), naive and GP planners, every candidate and the polished one,
// over more times than one batch holds; the velocities and accelerations evaluated after it are
// still right (the positions-only pass leaves nothing stale behind).
TEST_F(CandidateTrajectoryTest, PositionsAloneAreTheBatchedPositions) {
  PlannerOptions o;
  o.samples = 3;
  PlannerOptions d, f;
  d.float32 = false;
  f.float32 = true;
  TestPlanner gp(Planner(robot_->model, *gp_, o));
  TestPlanner nn(Planner(robot_->model, *ensemble_, d));
  TestPlanner nn32(Planner(robot_->model, *ensemble_, f));
  TestPlanner naive(Planner(robot_->model, *naive_));
  std::mt19937 rng(11);
  int polished = 0;
  for (const ocp::Task& task : Tasks(6, 1.5, 47)) {
    for (TestPlanner* p : {&nn, &nn32, &naive, &gp}) {
      ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
      std::vector<int> candidates = {p->result().returned};
      for (int c = 0; c < p->planner.num_candidates(); ++c) candidates.push_back(c);
      polished += p->result().returned == Planner::kPolished;
      for (int c : candidates) {
        const std::unique_ptr<ocp::Trajectory> view = p->Candidate(c);
        const int count = p->planner.capacity() + 5;
        std::uniform_real_distribution<double> time(0.0, task.tf);
        std::vector<double> t(count);
        for (double& x : t) x = time(rng);
        t[0] = 0.0;
        t[count - 1] = task.tf;
        Eigen::MatrixXd q(2, count), v(2, count), a(2, count), qp(2, count);
        view->EvaluateMany(t.data(), count, q, v, a);
        qp.setConstant(std::numeric_limits<double>::quiet_NaN());
        view->EvaluatePositions(t.data(), count, qp);
        EXPECT_LE((qp - q).cwiseAbs().maxCoeff(), 1e-13) << "candidate " << c;
        Eigen::MatrixXd q2(2, count), v2(2, count), a2(2, count);
        view->EvaluateMany(t.data(), count, q2, v2, a2);
        EXPECT_EQ(q2, q);
        EXPECT_EQ(v2, v);
        EXPECT_EQ(a2, a);
      }
    }
  }
  EXPECT_GT(polished, 0) << "no plan was polished: the combination's path is not covered";
}

// The default EvaluatePositions (a trajectory that does not override it) is Evaluate's q.
TEST(TrajectoryPositions, DefaultGivesTheEvaluatedPositions) {
  class Sine final : public ocp::Trajectory {
   public:
    int nv() const override { return 3; }
    double tf() const override { return 2.0; }
    void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                  Eigen::Ref<Eigen::VectorXd> a) const override {
      for (Eigen::Index i = 0; i < q.size(); ++i) {
        q(i) = std::sin((i + 1.0) * t);
        v(i) = (i + 1.0) * std::cos((i + 1.0) * t);
        a(i) = -(i + 1.0) * (i + 1.0) * q(i);
      }
    }
  } sine;
  const std::vector<double> t = {0.0, 0.25, 1.0, 1.9, 2.0};
  Eigen::MatrixXd q(3, 5);
  sine.EvaluatePositions(t.data(), 5, q);
  Eigen::VectorXd qg(3), vg(3), ag(3);
  for (int g = 0; g < 5; ++g) {
    sine.Evaluate(t[g], qg, vg, ag);
    EXPECT_EQ(q.col(g), qg);
  }
}

TEST_F(CandidateTrajectoryTest, RefusesUnknownCandidatesAndWorkspacesWithoutAPlan) {
  PlannerOptions o;
  o.polish_iterations = 0;
  TestPlanner nn(Planner(robot_->model, *ensemble_, o));
  EXPECT_THROW(nn.Candidate(0), InvalidArgument);  // nothing planned yet
  ASSERT_EQ(nn.Plan(Tasks(1, 1.0, 42).front()), PlanStatus::kOk);
  EXPECT_NO_THROW(nn.Candidate(nn.planner.num_candidates() - 1));
  EXPECT_THROW(nn.Candidate(nn.planner.num_candidates()), InvalidArgument);
  EXPECT_THROW(nn.Candidate(-1), InvalidArgument);
  EXPECT_THROW(nn.Candidate(Planner::kPolished), InvalidArgument);  // not polished
  const Planner other(robot_->model, *ensemble_, o);
  EXPECT_THROW(CandidateTrajectory(other, &nn.ws, 0), InvalidArgument);
}

}  // namespace
}  // namespace ecotraj::learning
