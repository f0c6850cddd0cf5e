// The GP regressor: the boundary property of its mean and standard deviation for every joint,
// its absence in the naive variant, and a fit to a synthetic residual.
#include "ecotraj/learning/gp_regressor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "tests/common/files.h"
#include "tests/common/options.h"
#include "tests/learning/synthetic_residuals.h"

namespace ecotraj::learning {
namespace {

ResidualDataset Synthetic(int tasks, unsigned seed) {
  return testing::SyntheticResiduals(tasks, seed);
}

TEST(GpRegressor, ResidualModelVanishesAtTheBoundariesAndFits) {
  const ResidualDataset train = Synthetic(12, 1), test = Synthetic(4, 2);
  GpRegressor gp;
  GpTrainOptions options;
  options.inducing = 60;
  options.max_iterations = 40;
  const GpTrainReport r = TrainGp(&gp, TargetKind::kResidual, train, test, options);
  ASSERT_EQ(gp.nv(), 2);
  const double spread = std::sqrt(test.residual.squaredNorm() / test.residual.size());
  EXPECT_LT(r.test_rmse, 0.2 * spread) << "test RMSE " << r.test_rmse << " spread " << spread;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);  // also far outside the data
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector2d q0(u(rng), u(rng)), qf(u(rng), u(rng));
    const double tf = 0.5 + std::abs(u(rng));
    for (double xi : {0.0, 1.0}) {
      Eigen::VectorXd mean, std_dev;
      gp.Predict(xi, q0, qf, tf, &mean, &std_dev);
      EXPECT_LE(mean.cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE(std_dev.cwiseAbs().maxCoeff(), 1e-6);  // sqrt of a variance <= 1e-12
    }
    Eigen::VectorXd mean, std_dev;
    gp.Predict(0.5, q0, qf, tf, &mean, &std_dev);
    EXPECT_GT(std_dev.minCoeff(), 0.0);
  }
}

TEST(GpRegressor, NaiveModelDoesNotVanishAtTheBoundaries) {
  const ResidualDataset train = Synthetic(8, 5);
  GpRegressor gp;
  GpTrainOptions options;
  options.inducing = 40;
  options.max_iterations = 20;
  TrainGp(&gp, TargetKind::kNaive, train, ResidualDataset{}, options);
  Eigen::VectorXd mean, std_dev;
  gp.Predict(0.0, Eigen::Vector2d(0.3, -0.2), Eigen::Vector2d(-0.5, 0.4), 1.3, &mean, &std_dev);
  EXPECT_GT(std_dev.maxCoeff(), 1e-6);  // uncertain about q(0): no structural guarantee
}

// Synthetic residuals whose amplitude varies from task to task independently of the inputs, so a
// task without data stays uncertain.
ResidualDataset WithTaskAmplitudes(ResidualDataset d, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> amplitude(-2.0, 2.0);
  std::vector<double> a(d.trajectory.back() + 1);
  for (double& v : a) v = amplitude(rng);
  for (int k = 0; k < d.size(); ++k) {
    const Eigen::RowVectorXd r = a[d.trajectory[k]] * d.residual.row(k);
    d.q.row(k) += r - d.residual.row(k);
    d.residual.row(k) = r;
  }
  return d;
}

// Rows of `a` followed by the rows of `b` (b's trajectories renumbered after a's).
ResidualDataset Concatenate(const ResidualDataset& a, const ResidualDataset& b) {
  ResidualDataset c = a;
  const int rows = a.size() + b.size();
  c.inputs.conservativeResize(rows, Eigen::NoChange);
  c.residual.conservativeResize(rows, Eigen::NoChange);
  c.q.conservativeResize(rows, Eigen::NoChange);
  c.inputs.bottomRows(b.size()) = b.inputs;
  c.residual.bottomRows(b.size()) = b.residual;
  c.q.bottomRows(b.size()) = b.q;
  for (int t : b.trajectory) c.trajectory.push_back(a.trajectory.back() + 1 + t);
  return c;
}

// Active learning: data added along a new task and a warm-start refit lower the posterior
// variance there and move the mean toward the new targets; the normalisers and the inducing
// inputs are kept (and, with added_inducing, extended).
TEST(GpRegressor, WarmStartRefitOnAddedDataLearnsTheNewTask) {
  const ResidualDataset base = WithTaskAmplitudes(Synthetic(10, 11), 1);
  const ResidualDataset added = WithTaskAmplitudes(Synthetic(1, 12), 2);
  const ResidualDataset enlarged = Concatenate(base, added);
  GpRegressor gp;
  GpTrainOptions options;
  options.inducing = 60;
  options.max_iterations = 40;
  TrainGp(&gp, TargetKind::kResidual, base, ResidualDataset{}, options);
  // Summed posterior variance and squared error of the mean over the new task's samples.
  auto variance_and_error = [&](const GpRegressor& g, double* variance, double* error) {
    *variance = *error = 0.0;
    for (int k = 0; k < added.size(); ++k) {
      const Eigen::RowVectorXd x = added.inputs.row(k);
      Eigen::VectorXd mean, std_dev;
      g.Predict(x(0), x.segment(1, 2).transpose(), x.segment(3, 2).transpose(), x(5), &mean,
                &std_dev);
      *variance += std_dev.squaredNorm();
      *error += (mean - added.residual.row(k).transpose()).squaredNorm();
    }
  };
  double variance_before, error_before;
  variance_and_error(gp, &variance_before, &error_before);
  ASSERT_GT(error_before, 1e-4);  // the new task is not predictable from the base data

  options.warm_start = true;
  options.max_iterations = 10;
  for (int added_inducing : {0, 10}) {
    SCOPED_TRACE("added_inducing " + std::to_string(added_inducing));
    GpRegressor refit = gp;
    options.added_inducing = added_inducing;
    const GpTrainReport r = TrainGp(&refit, TargetKind::kResidual, enlarged, added, options);
    double variance_after, error_after;
    variance_and_error(refit, &variance_after, &error_after);
    EXPECT_LT(variance_after, 0.5 * variance_before);
    EXPECT_LT(error_after, 0.5 * error_before);
    if (added_inducing > 0) {  // inducing inputs on the new task: its data pin it down
      EXPECT_LT(variance_after, 1e-2 * variance_before);
      EXPECT_LT(error_after, 1e-2 * error_before);
    }
    EXPECT_EQ(refit.input.shift, gp.input.shift);
    EXPECT_EQ(refit.input.scale, gp.input.scale);
    EXPECT_EQ(refit.output.scale, gp.output.scale);
    for (int i = 0; i < refit.nv(); ++i) {
      EXPECT_LE(r.joints[i].iterations, 10);
      const Eigen::MatrixXd& z = refit.joints[i].inducing();
      ASSERT_EQ(z.rows(), gp.joints[i].inducing().rows() + added_inducing);
      EXPECT_EQ(z.topRows(gp.joints[i].inducing().rows()), gp.joints[i].inducing());
    }
  }
  // A warm start needs a trained regressor of the same kind.
  GpRegressor empty;
  EXPECT_THROW(TrainGp(&empty, TargetKind::kResidual, enlarged, added, options),
               ecotraj::InvalidArgument);
  EXPECT_THROW(TrainGp(&gp, TargetKind::kNaive, enlarged, added, options),
               ecotraj::InvalidArgument);
}

TEST(GpRegressor, SaveLoadGivesIdenticalPredictionsAndRefusesEdits) {
  const ResidualDataset train = Synthetic(6, 9);
  GpRegressor gp;
  GpTrainOptions options;
  options.inducing = 30;
  options.max_iterations = 10;
  TrainGp(&gp, TargetKind::kResidual, train, ResidualDataset{}, options);
  const test::TempDir dir("gp_regressor_test");
  const std::string path = dir / "gp.json";
  SaveGp(gp, path);
  const GpRegressor loaded = LoadGp(path);
  for (double xi : {0.0, 0.2, 0.5, 0.9}) {
    Eigen::VectorXd m1, s1, m2, s2;
    gp.Predict(xi, Eigen::Vector2d(0.1, 0.4), Eigen::Vector2d(-0.3, 0.2), 1.2, &m1, &s1);
    loaded.Predict(xi, Eigen::Vector2d(0.1, 0.4), Eigen::Vector2d(-0.3, 0.2), 1.2, &m2, &s2);
    EXPECT_EQ(m1, m2);
    EXPECT_EQ(s1, s2);
  }
  const std::string saved = test::ReadBytes(path);
  std::string text = saved;
  const size_t alpha = text.find("\"alpha\"");
  ASSERT_NE(alpha, std::string::npos);
  const size_t digit = text.find_first_of("123456789", alpha);
  text[digit] = text[digit] == '9' ? '8' : text[digit] + 1;
  test::WriteBytes(path, text);
  EXPECT_THROW(LoadGp(path), ModelFileError);
  test::WriteBytes(path, saved.substr(0, 100));
  EXPECT_THROW(LoadGp(path), ModelFileError);
}

}  // namespace
}  // namespace ecotraj::learning

namespace ecotraj::learning {
namespace {

TEST(GpTrainOptions, IsValidNamesTheBadField) {
  std::string error;
  EXPECT_TRUE(GpTrainOptions{}.IsValid(&error)) << error;
  test::ExpectEachRefused<GpTrainOptions>({
      {"inducing", [](GpTrainOptions* o) { o->inducing = 0; }},
      {"max_iterations", [](GpTrainOptions* o) { o->max_iterations = -1; }},
      {"hyperparameter_rows", [](GpTrainOptions* o) { o->hyperparameter_rows = -1; }},
      {"added_inducing", [](GpTrainOptions* o) { o->added_inducing = -1; }},
      {"initial_noise_variances", [](GpTrainOptions* o) { o->initial_noise_variances.clear(); }},
      {"noise variance",
       [](GpTrainOptions* o) {
         o->initial_noise_variances = {0.1, 0.0};
       }},
      {"noise variance", [](GpTrainOptions* o) { o->initial_noise_variances = {std::nan("")}; }},
  });
}

}  // namespace
}  // namespace ecotraj::learning
