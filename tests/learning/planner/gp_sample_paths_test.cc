// The GP as candidates (learning/planner/gp_sample_paths.h): the mean and standard deviation
// are the posterior's, the sample functions have the posterior's spread, and the draws are
// seeded.
#include "ecotraj/learning/planner/gp_sample_paths.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/prior.h"
#include "tests/learning/planner/planner_fixture.h"

namespace ecotraj::learning {
namespace {

using testing::TestPlanner;
class GpSamplePathsTest : public testing::PlannerFixture {};

TEST_F(GpSamplePathsTest, MeanAndStdAreThePosteriors) {
  TestPlanner gp(Planner(robot_->model, *gp_));
  for (const ocp::Task& task : Tasks(5, 1.5, 17)) {
    ASSERT_EQ(gp.Plan(task), PlanStatus::kOk);
    const PlanResult& r = gp.result();
    for (int g = 0; g < r.node_t.size(); g += 5) {
      const double xi = r.node_t(g) / task.tf;
      Eigen::VectorXd mean, std_dev;
      gp_->Predict(xi, task.q0, task.qf, task.tf, &mean, &std_dev);
      // Variances (the square root amplifies rounding where the variance is near 0).
      for (int j = 0; j < 2; ++j) {
        const double sc = gp_->output.scale(j);
        const double sf2 = std::exp(gp_->joints[j].hyperparameters().log_signal_variance);
        EXPECT_NEAR(r.node_std(j, g) * r.node_std(j, g), std_dev(j) * std_dev(j),
                    1e-9 * sc * sc * sf2);  // cond(Kmm) ~ 1e8 times rounding
      }
      const ocp::CubicPrior prior(task.q0, task.qf, task.tf);
      Eigen::VectorXd p(2), pv(2), pa(2);
      prior.Evaluate(r.node_t(g), p, pv, pa);
      Eigen::MatrixXd q(2, 1), v(2, 1), a(2, 1);
      gp.Evaluate(0, &r.node_t(g), 1, q, v, a);
      EXPECT_LE((q.col(0) - p - mean).cwiseAbs().maxCoeff(), 1e-10);
    }
  }
}

// Empirical mean and variance of GP sample candidates at one point (joint j), minus the prior.
struct SampleMoments {
  Eigen::Vector2d mean, var;
};
SampleMoments Moments(TestPlanner& gp, const ocp::Task& task, double t, int samples) {
  Eigen::MatrixXd q(2, 1), v(2, 1), a(2, 1), all(2, samples);
  for (int c = 1; c <= samples; ++c) {
    gp.Evaluate(c, &t, 1, q, v, a);
    all.col(c - 1) = q.col(0);
  }
  const ocp::CubicPrior prior(task.q0, task.qf, task.tf);
  Eigen::VectorXd p(2), pv(2), pa(2);
  prior.Evaluate(t, p, pv, pa);
  SampleMoments m;
  for (int j = 0; j < 2; ++j) {
    const double mean = all.row(j).mean();
    m.mean(j) = mean - p(j);
    m.var(j) = (all.row(j).array() - mean).square().sum() / (samples - 1);
  }
  return m;
}

// Without prior features the sample functions are draws of the inducing outputs from q(u): their
// mean over many draws is the posterior mean and their variance the inducing part
// k_xm Sigma^-1 k_mx of the posterior variance, computed here from the fitted state directly.
TEST_F(GpSamplePathsTest, InducingSamplesHaveThePosteriorInducingSpread) {
  PlannerOptions o;
  o.samples = 4000;
  o.prior_features = 0;
  TestPlanner gp(Planner(robot_->model, *gp_, o));
  const ocp::Task task = Tasks(1, 1.0, 18).front();
  ASSERT_EQ(gp.Plan(task), PlanStatus::kOk);
  const SampleMoments m = Moments(gp, task, 0.4 * task.tf, o.samples);
  Eigen::RowVectorXd x(6);
  x << 0.4, task.q0.transpose(), task.qf.transpose(), task.tf;
  Eigen::VectorXd pm, ps;
  gp_->Predict(0.4, task.q0, task.qf, task.tf, &pm, &ps);
  for (int j = 0; j < 2; ++j) {
    const SvgpState s = gp_->joints[j].State();
    const BoundaryKernel kernel(gp_->input, s.hyperparameters);
    const Eigen::MatrixXd kxm = kernel.Matrix(x, s.inducing);
    const Eigen::LLT<Eigen::MatrixXd> l(s.kmm);
    const Eigen::MatrixXd y = l.matrixL().solve(kxm.transpose());
    const double var_u = gp_->output.scale(j) * gp_->output.scale(j) *
                         y.col(0).dot(Eigen::LLT<Eigen::MatrixXd>(s.b).solve(y.col(0)));
    EXPECT_NEAR(m.mean(j), pm(j), 5.0 * std::sqrt(var_u / o.samples) + 1e-12);
    EXPECT_NEAR(m.var(j), var_u, 0.1 * var_u + 1e-15);
    EXPECT_LE(var_u, ps(j) * ps(j) * (1.0 + 1e-9));
  }
}

// With prior features (pathwise conditioning) the spread approaches the full posterior variance:
// far from the data (where it is the prior's) to 15 %, near it to the features' resolution; the
// mean stays the posterior's.
TEST_F(GpSamplePathsTest, PathwiseSamplesHaveThePosteriorSpread) {
  PlannerOptions o;
  o.samples = 1000;
  o.prior_features = 300;
  TestPlanner gp(Planner(robot_->model, *gp_, o));
  for (double spread : {1.0, 3.0}) {
    const ocp::Task task = Tasks(1, spread, 21).front();
    ASSERT_EQ(gp.Plan(task), PlanStatus::kOk);
    const SampleMoments m = Moments(gp, task, 0.4 * task.tf, o.samples);
    Eigen::VectorXd pm, ps;
    gp_->Predict(0.4, task.q0, task.qf, task.tf, &pm, &ps);
    for (int j = 0; j < 2; ++j) {
      // The features approximate the kernel to about 1/sqrt(F) of the prior variance, which
      // bounds how well the conditional part k_xx - Q_xx is resolved where it is small.
      const double sx = ocp::BoundaryScaling(0.4).value * gp_->output.scale(j);
      const double prior_var =
          sx * sx * std::exp(gp_->joints[j].hyperparameters().log_signal_variance);
      EXPECT_NEAR(m.var(j), ps(j) * ps(j), 0.15 * ps(j) * ps(j) + 0.05 * prior_var) << spread;
      EXPECT_NEAR(m.mean(j), pm(j), 5.0 * ps(j) / std::sqrt(o.samples)) << spread;
    }
  }
}

TEST_F(GpSamplePathsTest, DeterministicWithASeed) {
  PlannerOptions o;
  o.samples = 6;
  o.seed = 5;
  TestPlanner a(Planner(robot_->model, *gp_, o)), b(Planner(robot_->model, *gp_, o));
  o.seed = 6;
  TestPlanner c(Planner(robot_->model, *gp_, o));
  const ocp::Task task = Tasks(1, 1.0, 20).front();
  ASSERT_EQ(a.Plan(task), PlanStatus::kOk);
  ASSERT_EQ(b.Plan(task), PlanStatus::kOk);
  ASSERT_EQ(c.Plan(task), PlanStatus::kOk);
  EXPECT_EQ(a.result().energies, b.result().energies);
  EXPECT_NE(a.result().energies.tail(6), c.result().energies.tail(6));
  EXPECT_EQ(a.result().energies(0), c.result().energies(0));  // the mean does not depend on it
}

// Joints with different numbers of inducing inputs (a warm-start refit may append some per
// joint, gp_regressor.h): the standard deviation is still the posterior's for every joint.
TEST_F(GpSamplePathsTest, JointsMayHaveDifferentInducingInputs) {
  GpRegressor gp = *gp_;
  ResidualDataset data = testing::SyntheticResiduals(20, 9);
  for (int j = 0; j < 2; ++j) {
    const int m = j == 0 ? 12 : 30;  // inducing inputs of joint j: the first m rows
    const Eigen::MatrixXd z = data.inputs.topRows(m);
    Eigen::VectorXd y = data.residual.col(j);
    y = (y.array() - gp.output.shift(j)) / gp.output.scale(j);
    gp.joints[j].Fit(gp.input, data.inputs, y, z, gp_->joints[j].hyperparameters());
  }
  ASSERT_NE(gp.joints[0].inducing().rows(), gp.joints[1].inducing().rows());
  TestPlanner p(Planner(robot_->model, gp));
  for (const ocp::Task& task : Tasks(5, 1.0, 46)) {
    ASSERT_EQ(p.Plan(task), PlanStatus::kOk);
    const PlanResult& r = p.result();
    for (int g = 0; g < r.node_t.size(); g += 3) {
      Eigen::VectorXd mean, std_dev;
      gp.Predict(r.node_t(g) / task.tf, task.q0, task.qf, task.tf, &mean, &std_dev);
      for (int j = 0; j < 2; ++j) {
        const double sc = gp.output.scale(j);
        const double sf2 = std::exp(gp.joints[j].hyperparameters().log_signal_variance);
        EXPECT_NEAR(r.node_std(j, g) * r.node_std(j, g), std_dev(j) * std_dev(j),
                    1e-9 * sc * sc * sf2);
      }
    }
  }
}

TEST_F(GpSamplePathsTest, NamesAndRefusals) {
  const GpSamplePaths paths(*gp_, 3, 4, 1);
  EXPECT_EQ(paths.num_candidates(), 4);
  EXPECT_EQ(paths.nv(), 2);
  EXPECT_EQ(paths.CandidateName(0), "mean");
  EXPECT_EQ(paths.CandidateName(3), "sample 3");
  EXPECT_THROW(GpSamplePaths(GpRegressor{}, 3, 4, 1), InvalidArgument);
  EXPECT_THROW(GpSamplePaths(*gp_, -1, 4, 1), InvalidArgument);
}

}  // namespace
}  // namespace ecotraj::learning
