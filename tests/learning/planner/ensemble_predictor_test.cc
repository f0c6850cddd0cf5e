// The NN ensemble as candidates (learning/planner/ensemble_predictor.h): the mean and every
// member, and the standard deviation across the members.
#include "ecotraj/learning/planner/ensemble_predictor.h"

#include <gtest/gtest.h>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/prior.h"
#include "tests/learning/planner/planner_fixture.h"

namespace ecotraj::learning {
namespace {

using testing::TestPlanner;
class EnsemblePredictorTest : public testing::PlannerFixture {};

TEST_F(EnsemblePredictorTest, CandidatesAreTheMembersAndTheirMean) {
  PlannerOptions o;
  o.float32 = false;  // the members' double predictions, to rounding
  TestPlanner nn(Planner(robot_->model, *ensemble_, o));
  for (const ocp::Task& task : Tasks(5, 1.5, 16)) {
    ASSERT_EQ(nn.Plan(task), PlanStatus::kOk);
    const PlanResult& r = nn.result();
    for (int g = 0; g < r.node_t.size(); g += 7) {
      const double xi = r.node_t(g) / task.tf;
      Eigen::VectorXd mean, std_dev;
      ensemble_->Predict(xi, task.q0, task.qf, task.tf, &mean, &std_dev);
      EXPECT_LE((r.node_std.col(g) - std_dev).cwiseAbs().maxCoeff(), 1e-12);
      const ocp::CubicPrior prior(task.q0, task.qf, task.tf);
      Eigen::VectorXd p(2), pv(2), pa(2);
      prior.Evaluate(r.node_t(g), p, pv, pa);
      for (int c = 0; c < nn.planner.num_candidates(); ++c) {
        Eigen::VectorXd want = mean;
        if (c > 0) {
          Eigen::VectorXd dy(2), ddy(2);
          ensemble_->members[c - 1].Predict(xi, task.q0, task.qf, task.tf, want, dy, ddy);
        }
        Eigen::MatrixXd q(2, 1), v(2, 1), a(2, 1);
        nn.Evaluate(c, &r.node_t(g), 1, q, v, a);
        EXPECT_LE((q.col(0) - p - want).cwiseAbs().maxCoeff(), 1e-12);
      }
    }
    EXPECT_GT(r.uncertainty, 0.0);
  }
}

// The members' predictions at a batch of points are ResidualNetwork::Predict's at each (to
// rounding: the vector kernels of matmul.h may round a point differently inside a batch).
TEST_F(EnsemblePredictorTest, MembersAreThePredictionsOfTheNetworks) {
  const EnsemblePredictor predictor(*ensemble_);
  EXPECT_EQ(predictor.num_candidates(), 4);
  EXPECT_EQ(predictor.CandidateName(0), "mean");
  EXPECT_EQ(predictor.CandidateName(2), "member 2");
  const std::unique_ptr<PredictorWorkspace> ws = predictor.MakeWorkspace(5);
  const double xi[5] = {0.0, 0.1, 0.5, 0.77, 1.0};
  for (const ocp::Task& task : Tasks(3, 1.0, 45)) {
    predictor.SetTask(task, ws.get());
    predictor.EvaluateAll(xi, 5, ws.get());
    for (int k = 1; k < predictor.num_candidates(); ++k) {
      for (int g = 0; g < 5; ++g) {
        Eigen::VectorXd y(2), dy(2), ddy(2);
        ensemble_->members[k - 1].Predict(xi[g], task.q0, task.qf, task.tf, y, dy, ddy);
        EXPECT_LE((ws->candidates[k].y.col(g) - y).cwiseAbs().maxCoeff(), 1e-13);
        EXPECT_LE((ws->candidates[k].dy.col(g) - dy).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LE((ws->candidates[k].ddy.col(g) - ddy).cwiseAbs().maxCoeff(), 1e-11);
      }
    }
  }
}

TEST_F(EnsemblePredictorTest, RefusesEnsemblesItCannotEvaluate) {
  EXPECT_THROW(EnsemblePredictor(NnEnsemble{}), InvalidArgument);
  NnEnsemble mixed = *ensemble_;
  mixed.members.push_back(ResidualNetwork(TargetKind::kResidual, 2, {5}));
  EXPECT_THROW(EnsemblePredictor{mixed}, InvalidArgument);
  NnEnsemble kinds = *ensemble_;
  kinds.members.push_back(naive_->members.front());
  EXPECT_THROW(EnsemblePredictor{kinds}, InvalidArgument);
}

}  // namespace
}  // namespace ecotraj::learning
