// Sparse GP with the boundary kernel: the boundary property, equality with the exact GP when the
// inducing points are the data, exact xi-derivatives, the collapsed bound, and the Ceres fit.
#include "ecotraj/learning/svgp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {
namespace {

// Inputs (xi, q0, qf, tf) for nv = 1 and targets y = s(xi) * 0.5 sin(2 pi xi) (qf - q0).
struct Problem {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
  Normalizer input;
};

Problem MakeProblem(int tasks, int per_task, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Problem p;
  p.x.resize(tasks * per_task, 4);
  p.y.resize(tasks * per_task);
  for (int t = 0; t < tasks; ++t) {
    const double q0 = u(rng), qf = u(rng), tf = 1.5 + 0.5 * u(rng);
    for (int k = 0; k < per_task; ++k) {
      const int r = t * per_task + k;
      const double xi = (k + 0.5 * (1.0 + u(rng)) * 0.9) / per_task;
      p.x.row(r) << xi, q0, qf, tf;
      p.y(r) = ocp::BoundaryScaling(xi).value * 0.5 * std::sin(2 * M_PI * xi) * (qf - q0);
    }
  }
  p.input = Normalizer::Fit(p.x, false);
  return p;
}

GpHyperparameters RandomHyper(std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  GpHyperparameters h;
  h.log_lengthscales = Eigen::VectorXd(4);
  for (int i = 0; i < 4; ++i) h.log_lengthscales(i) = 0.5 * u(*rng);
  // The boundary kernel's prior variance is sf^2 s(xi)^2 <= sf^2 / 256: sf^2 ~ 100 makes the
  // data informative against noise ~1e-4.
  h.log_signal_variance = std::log(100.0) + u(*rng);
  h.log_noise_variance = std::log(1e-4) + u(*rng);
  return h;
}

TEST(Svgp, BoundaryPropertyForMeanVarianceSamplesAndDerivative) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 5; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const Problem p = MakeProblem(6, 8, 10 + trial);
    const Eigen::MatrixXd z = p.x.topRows(20);
    Svgp gp;
    gp.Fit(p.input, p.x, p.y, z, RandomHyper(&rng));
    Eigen::MatrixXd grid(11, 4);
    for (int k = 0; k < 11; ++k) grid.row(k) << k / 10.0, 0.3, -0.4, 1.7;
    for (double xi : {0.0, 1.0}) {
      Eigen::RowVectorXd x(4);
      x << xi, 0.3, -0.4, 1.7;
      double m, dm, ddm;
      gp.MeanWithXiDerivatives(x, &m, &dm, &ddm);
      EXPECT_LE(std::abs(gp.mean(x)), 1e-12);
      EXPECT_LE(std::abs(m), 1e-12);
      EXPECT_LE(std::abs(dm), 1e-12);
      EXPECT_LE(gp.variance(x), 1e-12);
      EXPECT_TRUE(std::isfinite(ddm));
    }
    const Eigen::MatrixXd samples = gp.Samples(grid, 20, 7);
    EXPECT_LE(samples.row(0).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LE(samples.row(10).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_GT(samples.row(5).cwiseAbs().maxCoeff(), 0.0);  // interior samples do vary
  }
}

TEST(Svgp, InducingPointsAtTheDataGiveTheExactPosterior) {
  const Problem p = MakeProblem(4, 6, 3);
  std::mt19937 rng(5);
  GpHyperparameters h = RandomHyper(&rng);
  h.log_noise_variance = std::log(1e-3);
  Svgp gp;
  gp.Fit(p.input, p.x, p.y, p.x, h);
  double mean_scale = 0.0;
  const BoundaryKernel kernel(p.input, h);
  Eigen::MatrixXd k = kernel.Matrix(p.x, p.x);
  k.diagonal().array() += std::exp(h.log_noise_variance);
  const Eigen::LLT<Eigen::MatrixXd> llt(k);
  const Problem probe = MakeProblem(3, 5, 99);
  for (int i = 0; i < probe.x.rows(); ++i) {
    const Eigen::VectorXd ks = kernel.Matrix(p.x, probe.x.row(i));
    const double mean = ks.dot(llt.solve(p.y));
    const double var = kernel(probe.x.row(i), probe.x.row(i)) - ks.dot(llt.solve(ks));
    // Equal up to the effect of Kmm's jitter (1e-8 of its diagonal against noise 1e-3).
    EXPECT_NEAR(gp.mean(probe.x.row(i)), mean, 1e-4 * std::max(1e-4, std::abs(mean)));
    EXPECT_NEAR(gp.variance(probe.x.row(i)), var, 1e-4 * std::max(1e-6, var));
    mean_scale = std::max(mean_scale, std::abs(mean));
  }
  EXPECT_GT(mean_scale, 1e-3);  // the data are informative: the check above is not vacuous
  // The collapsed bound is then the exact log marginal likelihood.
  const double n = p.x.rows();
  double log_det = 0.0;
  for (int i = 0; i < n; ++i) log_det += 2.0 * std::log(llt.matrixLLT()(i, i));
  const double exact =
      -0.5 * p.y.dot(llt.solve(p.y)) - 0.5 * log_det - 0.5 * n * std::log(2 * M_PI);
  EXPECT_NEAR(gp.bound(), exact, 1e-5 * std::abs(exact));
}

TEST(Svgp, MeanXiDerivativesMatchFiniteDifferences) {
  const Problem p = MakeProblem(5, 8, 8);
  std::mt19937 rng(6);
  Svgp gp;
  gp.Fit(p.input, p.x, p.y, p.x.topRows(25), RandomHyper(&rng));
  for (double xi : {0.13, 0.4, 0.77}) {
    Eigen::RowVectorXd x(4);
    x << xi, -0.2, 0.6, 1.4;
    double m, dm, ddm;
    gp.MeanWithXiDerivatives(x, &m, &dm, &ddm);
    EXPECT_NEAR(m, gp.mean(x), 1e-14);
    const double h = 1e-5;
    Eigen::RowVectorXd xp = x, xm = x;
    xp(0) += h;
    xm(0) -= h;
    double mp, dmp, ddmp, mm, dmm, ddmm;
    gp.MeanWithXiDerivatives(xp, &mp, &dmp, &ddmp);
    gp.MeanWithXiDerivatives(xm, &mm, &dmm, &ddmm);
    EXPECT_NEAR(dm, (mp - mm) / (2 * h), 1e-6 * std::max(1.0, std::abs(dm)));
    EXPECT_NEAR(ddm, (dmp - dmm) / (2 * h), 1e-5 * std::max(1.0, std::abs(ddm)));
  }
}

// Finite differences of F against CollapsedBoundGradient at seeded random hyperparameters, with
// and without the boundary scaling, with inducing points a subset of the rows and apart from them.
TEST(Svgp, AnalyticBoundGradientMatchesFiniteDifferences) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const bool boundary = trial % 2 == 0;
    const unsigned seed = 100 + trial;
    SCOPED_TRACE("trial " + std::to_string(trial) + " seed " + std::to_string(seed) +
                 (boundary ? " boundary" : " plain"));
    const Problem p = MakeProblem(5, 8, seed);
    // Inducing inputs: rows of the data for even trials, perturbed rows for odd ones.
    Eigen::MatrixXd z = p.x.topRows(12 + trial % 7);
    if (trial % 4 >= 2) {
      for (int i = 0; i < z.rows(); ++i) {
        z(i, 0) = std::clamp(z(i, 0) + 0.05 * u(rng), 0.0, 1.0);
        for (int j = 1; j < 4; ++j) z(i, j) += 0.1 * u(rng);
      }
    }
    GpHyperparameters h = RandomHyper(&rng);
    for (int i = 0; i < 4; ++i) h.log_lengthscales(i) = u(rng);
    h.boundary_scaling = boundary;
    if (!boundary) h.log_signal_variance = u(rng);  // plain RBF: prior variance sf^2 itself
    h.log_noise_variance = std::log(1e-3) + 2.0 * u(rng);
    Eigen::VectorXd g;
    const double f = CollapsedBoundGradient(p.input, p.x, p.y, z, h, &g);
    ASSERT_TRUE(std::isfinite(f));
    EXPECT_EQ(f, CollapsedBound(p.input, p.x, p.y, z, h));
    ASSERT_EQ(g.size(), 6);
    auto bound_at = [&](int k, double step) {
      GpHyperparameters q = h;
      if (k < 4) q.log_lengthscales(k) += step;
      if (k == 4) q.log_signal_variance += step;
      if (k == 5) q.log_noise_variance += step;
      return CollapsedBound(p.input, p.x, p.y, z, q);
    };
    // Five-point central differences with a step of 1e-3: F's rounding (Kmm's condition number
    // reaches ~1e8 under the boundary kernel) dominates smaller steps.
    for (int k = 0; k < 6; ++k) {
      const double step = 1e-3;
      const double numeric = (8.0 * (bound_at(k, step) - bound_at(k, -step)) -
                              (bound_at(k, 2 * step) - bound_at(k, -2 * step))) /
                             (12.0 * step);
      EXPECT_NEAR(g(k), numeric, 1e-5 * std::max(1.0, std::abs(g(k))))
          << "parameter " << k << " bound " << f;
    }
  }
}

TEST(Svgp, CeresFitRaisesTheBoundAndPredicts) {
  const Problem p = MakeProblem(10, 10, 21);
  GpHyperparameters h;
  h.log_lengthscales = Eigen::VectorXd::Zero(4);
  h.log_signal_variance = 0.0;
  h.log_noise_variance = std::log(1e-3);
  Svgp gp;
  const GpFitReport r = FitGpHyperparameters(p.input, p.x, p.y, p.x.topRows(40), &h, &gp, 60);
  EXPECT_GT(r.final_bound, r.initial_bound);
  const Problem test = MakeProblem(5, 10, 22);
  double se = 0.0, ss = 0.0;
  for (int i = 0; i < test.x.rows(); ++i) {
    se += std::pow(gp.mean(test.x.row(i)) - test.y(i), 2);
    ss += test.y(i) * test.y(i);
  }
  EXPECT_LT(std::sqrt(se / ss), 0.1) << "relative test RMSE";
}

// Hyperparameters fitted on a seeded subset of the rows: q(u) and the reported bound use all rows.
TEST(Svgp, FitOnARowSubsetKeepsQOfUOnAllRows) {
  const Problem p = MakeProblem(10, 10, 23);
  GpFitOptions options;
  options.max_iterations = 60;
  options.hyperparameter_rows = 50;
  options.seed = 4;
  GpHyperparameters h;
  h.log_lengthscales = Eigen::VectorXd::Zero(4);
  h.log_signal_variance = std::log(100.0);
  h.log_noise_variance = std::log(1e-2);
  const Eigen::MatrixXd z = p.x.topRows(40);
  Svgp gp;
  const GpFitReport r = FitGpHyperparameters(p.input, p.x, p.y, z, options, &h, &gp);
  EXPECT_EQ(r.fit_rows, 50);
  EXPECT_GT(r.iterations, 0);
  EXPECT_GT(r.final_bound, r.initial_bound);
  EXPECT_EQ(r.final_bound, CollapsedBound(p.input, p.x, p.y, z, h));
  Svgp all_rows;
  all_rows.Fit(p.input, p.x, p.y, z, h);
  EXPECT_EQ(gp.bound(), all_rows.bound());
  EXPECT_EQ(gp.Means(p.x), all_rows.Means(p.x));
  const Problem test = MakeProblem(5, 10, 24);
  const double relative = (gp.Means(test.x) - test.y).norm() / test.y.norm();
  EXPECT_LT(relative, 0.1) << "relative test RMSE";
  for (int i = 0; i < test.x.rows(); i += 7) {
    EXPECT_NEAR(gp.Means(test.x.row(i))(0), gp.mean(test.x.row(i)), 1e-12);
  }
}

}  // namespace
}  // namespace ecotraj::learning
