// The GP regressor: the boundary property of its mean and standard deviation for every joint,
// its absence in the naive variant, and a fit to a synthetic residual.
#include "learning/gp_regressor.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "learning/nn_ensemble.h"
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

TEST(GpRegressor, SaveLoadGivesIdenticalPredictionsAndRefusesEdits) {
  const ResidualDataset train = Synthetic(6, 9);
  GpRegressor gp;
  GpTrainOptions options;
  options.inducing = 30;
  options.max_iterations = 10;
  TrainGp(&gp, TargetKind::kResidual, train, ResidualDataset{}, options);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("ecotraj_gp_" + std::to_string(::getpid()) + ".json"))
                               .string();
  SaveGp(gp, path);
  const GpRegressor loaded = LoadGp(path);
  for (double xi : {0.0, 0.2, 0.5, 0.9}) {
    Eigen::VectorXd m1, s1, m2, s2;
    gp.Predict(xi, Eigen::Vector2d(0.1, 0.4), Eigen::Vector2d(-0.3, 0.2), 1.2, &m1, &s1);
    loaded.Predict(xi, Eigen::Vector2d(0.1, 0.4), Eigen::Vector2d(-0.3, 0.2), 1.2, &m2, &s2);
    EXPECT_EQ(m1, m2);
    EXPECT_EQ(s1, s2);
  }
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string text = buffer.str();
  const size_t alpha = text.find("\"alpha\"");
  ASSERT_NE(alpha, std::string::npos);
  const size_t digit = text.find_first_of("123456789", alpha);
  text[digit] = text[digit] == '9' ? '8' : text[digit] + 1;
  std::ofstream(path) << text;
  EXPECT_THROW(LoadGp(path), ModelFileError);
  std::ofstream(path) << buffer.str().substr(0, 100);
  EXPECT_THROW(LoadGp(path), ModelFileError);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ecotraj::learning
