// The residual regressor (learning/residual_network.h): the residual model and its first
// xi-derivative vanish at xi = 0 and 1 for any weights (also large ones), its xi-derivatives
// agree with finite differences, Predict agrees with an independent computation through the MLP
// and with PredictBatch, the batched PredictAlongXi with Predict; the naive model has no boundary
// property; Normalizer::Fit.
#include "ecotraj/learning/residual_network.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {
namespace {

Eigen::VectorXd Normal(int n, std::mt19937& rng, double mean = 0.0, double stddev = 1.0) {
  std::normal_distribution<double> dist(mean, stddev);
  Eigen::VectorXd v(n);
  for (int k = 0; k < n; ++k) v(k) = dist(rng);
  return v;
}

Eigen::VectorXd Uniform(int n, std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> dist(lo, hi);
  Eigen::VectorXd v(n);
  for (int k = 0; k < n; ++k) v(k) = dist(rng);
  return v;
}

struct Task {
  Eigen::VectorXd q0, qf;
  double tf;
};

Task RandomTask(int nv, std::mt19937& rng) {
  return {Uniform(nv, rng, -2.0, 2.0), Uniform(nv, rng, -2.0, 2.0), Uniform(1, rng, 0.5, 4.0)(0)};
}

// A network with random weights (N(0, weight_std)) and non-trivial normalisers.
ResidualNetwork RandomNetwork(TargetKind kind, int nv, const std::vector<int>& hidden,
                              unsigned seed, double weight_std) {
  std::mt19937 rng(seed);
  ResidualNetwork net(kind, nv, hidden);
  const int d = 2 * nv + 2;
  net.input.shift = Normal(d, rng, 0.0, 0.5);
  net.input.scale = Uniform(d, rng, 0.2, 2.0);
  net.output.shift = kind == TargetKind::kNaive ? Normal(nv, rng) : Eigen::VectorXd::Zero(nv);
  net.output.scale = Uniform(nv, rng, 0.05, 3.0);
  net.parameters = Normal(net.mlp().num_parameters(), rng, 0.0, weight_std);
  return net;
}

struct Prediction {
  Eigen::VectorXd y, dy, ddy;
};

Prediction PredictAt(const ResidualNetwork& net, double xi, const Task& t) {
  Prediction p{Eigen::VectorXd(net.nv()), Eigen::VectorXd(net.nv()), Eigen::VectorXd(net.nv())};
  net.Predict(xi, t.q0, t.qf, t.tf, p.y, p.dy, p.ddy);
  return p;
}

Eigen::VectorXd InputRow(double xi, const Task& t) {
  const int nv = static_cast<int>(t.q0.size());
  Eigen::VectorXd x(2 * nv + 2);
  x << xi, t.q0, t.qf, t.tf;
  return x;
}

struct Case {
  int nv;
  std::vector<int> hidden;
  double weight_std;
};

const std::vector<Case> kCases = {{1, {8}, 1.0},      {1, {16, 16}, 3.0}, {2, {10, 10}, 1.0},
                                  {2, {20, 20}, 3.0}, {6, {32, 32}, 1.0}, {6, {32, 32}, 3.0},
                                  {3, {5, 5, 5}, 3.0}};

TEST(ResidualNetwork, ResidualAndItsDerivativeVanishAtBothEnds) {
  for (const Case& c : kCases) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
      SCOPED_TRACE(testing::Message()
                   << "nv " << c.nv << ", " << c.hidden.size() << " hidden layers, weights N(0, "
                   << c.weight_std << "), seed " << seed);
      const ResidualNetwork net =
          RandomNetwork(TargetKind::kResidual, c.nv, c.hidden, seed, c.weight_std);
      std::mt19937 rng(1000 + seed);
      for (int trial = 0; trial < 4; ++trial) {
        const Task task = RandomTask(c.nv, rng);
        for (double xi : {0.0, 1.0}) {
          const Prediction p = PredictAt(net, xi, task);
          for (int i = 0; i < c.nv; ++i) {
            EXPECT_LE(std::abs(p.y(i)), 1e-12) << "xi " << xi << " joint " << i;
            EXPECT_LE(std::abs(p.dy(i)), 1e-12) << "xi " << xi << " joint " << i;
            EXPECT_TRUE(std::isfinite(p.ddy(i))) << "xi " << xi << " joint " << i;
          }
        }
        // ... while the residual is not identically zero inside.
        const Prediction mid = PredictAt(net, 0.37, task);
        EXPECT_GT(mid.y.cwiseAbs().maxCoeff(), 1e-6);
      }
    }
  }
}

TEST(ResidualNetwork, PredictIsTheBoundaryScaledNetworkOutput) {
  // Independent computation: x~ = (x - shift) / scale, o = mlp(x~), r = s(xi) sigma o for the
  // residual model, q = mu + sigma o for the naive one.
  for (TargetKind kind : {TargetKind::kResidual, TargetKind::kNaive}) {
    SCOPED_TRACE(TargetKindName(kind));
    const ResidualNetwork net = RandomNetwork(kind, 2, {6, 7}, 5, 1.0);
    std::mt19937 rng(55);
    for (int trial = 0; trial < 10; ++trial) {
      const Task task = RandomTask(2, rng);
      const double xi = Uniform(1, rng, 0.0, 1.0)(0);
      const Eigen::VectorXd xn =
          (InputRow(xi, task) - net.input.shift).cwiseQuotient(net.input.scale);
      Mlp::Workspace ws;
      Eigen::MatrixXd o;
      net.mlp().Forward(net.parameters, xn, &ws, &o);
      const Eigen::VectorXd so = net.output.scale.cwiseProduct(o.col(0));
      const Eigen::VectorXd expected = kind == TargetKind::kResidual
                                           ? Eigen::VectorXd(ocp::BoundaryScaling(xi).value * so)
                                           : Eigen::VectorXd(net.output.shift + so);
      const Prediction p = PredictAt(net, xi, task);
      EXPECT_LE((p.y - expected).cwiseAbs().maxCoeff(), 1e-12) << "xi " << xi;
    }
  }
  EXPECT_STREQ(TargetKindName(TargetKind::kResidual), "residual");
  EXPECT_STREQ(TargetKindName(TargetKind::kNaive), "naive");
}

TEST(ResidualNetwork, XiDerivativesMatchFiniteDifferences) {
  for (TargetKind kind : {TargetKind::kResidual, TargetKind::kNaive}) {
    for (const Case& c : kCases) {
      for (unsigned seed = 1; seed <= 3; ++seed) {
        SCOPED_TRACE(testing::Message()
                     << TargetKindName(kind) << ", nv " << c.nv << ", " << c.hidden.size()
                     << " hidden layers, weights N(0, " << c.weight_std << "), seed " << seed);
        const ResidualNetwork net = RandomNetwork(kind, c.nv, c.hidden, seed, c.weight_std);
        std::mt19937 rng(2000 + seed);
        for (double xi : {0.013, 0.2, 0.5, 0.77, 0.991}) {
          const Task task = RandomTask(c.nv, rng);
          const Prediction p = PredictAt(net, xi, task);
          const double h1 = 1e-6, h2 = 1e-4;
          const Prediction plus1 = PredictAt(net, xi + h1, task);
          const Prediction minus1 = PredictAt(net, xi - h1, task);
          const Prediction plus2 = PredictAt(net, xi + h2, task);
          const Prediction minus2 = PredictAt(net, xi - h2, task);
          const Eigen::VectorXd fd_dy = (plus1.y - minus1.y) / (2 * h1);
          const Eigen::VectorXd fd_ddy = (plus1.dy - minus1.dy) / (2 * h1);
          const Eigen::VectorXd fd2_ddy = (plus2.y - 2 * p.y + minus2.y) / (h2 * h2);
          const double s1 = std::max(1.0, p.dy.cwiseAbs().maxCoeff());
          const double s2 = std::max(1.0, p.ddy.cwiseAbs().maxCoeff());
          for (int i = 0; i < c.nv; ++i) {
            EXPECT_NEAR(p.dy(i), fd_dy(i), 1e-6 * s1) << "xi " << xi << " joint " << i;
            EXPECT_NEAR(p.ddy(i), fd_ddy(i), 1e-6 * s2) << "xi " << xi << " joint " << i;
            EXPECT_NEAR(p.ddy(i), fd2_ddy(i), 1e-4 * s2) << "xi " << xi << " joint " << i;
          }
        }
      }
    }
  }
}

TEST(ResidualNetwork, PredictBatchEqualsPredictRowByRow) {
  for (TargetKind kind : {TargetKind::kResidual, TargetKind::kNaive}) {
    for (const Case& c : kCases) {
      SCOPED_TRACE(testing::Message() << TargetKindName(kind) << ", nv " << c.nv
                                      << ", weights N(0, " << c.weight_std << ")");
      const ResidualNetwork net = RandomNetwork(kind, c.nv, c.hidden, 17, c.weight_std);
      std::mt19937 rng(3);
      const int rows = 40;
      Eigen::MatrixXd inputs(rows, 2 * c.nv + 2);
      std::vector<Task> tasks;
      for (int k = 0; k < rows; ++k) {
        tasks.push_back(RandomTask(c.nv, rng));
        // Both ends included.
        const double xi = k == 0 ? 0.0 : k == rows - 1 ? 1.0 : Uniform(1, rng, 0.0, 1.0)(0);
        inputs.row(k) = InputRow(xi, tasks.back()).transpose();
      }
      const Eigen::MatrixXd batch = net.PredictBatch(inputs);
      ASSERT_EQ(batch.rows(), rows);
      ASSERT_EQ(batch.cols(), c.nv);
      for (int k = 0; k < rows; ++k) {
        const Prediction p = PredictAt(net, inputs(k, 0), tasks[k]);
        for (int i = 0; i < c.nv; ++i) {
          EXPECT_NEAR(batch(k, i), p.y(i), 1e-12 * std::max(1.0, std::abs(p.y(i))))
              << "row " << k << " joint " << i;
        }
      }
      if (kind == TargetKind::kResidual) {
        EXPECT_LE(batch.row(0).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LE(batch.row(rows - 1).cwiseAbs().maxCoeff(), 1e-12);
      }
    }
  }
}

TEST(ResidualNetwork, NaiveModelDoesNotVanishAtTheBoundaries) {
  // The ablation: q(0) = q0 and q'(0) = 0 hold only approximately (after training), never by
  // construction.
  for (const Case& c : kCases) {
    for (unsigned seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE(testing::Message() << "nv " << c.nv << ", seed " << seed);
      const ResidualNetwork net =
          RandomNetwork(TargetKind::kNaive, c.nv, c.hidden, seed, c.weight_std);
      std::mt19937 rng(4000 + seed);
      const Task task = RandomTask(c.nv, rng);
      const Prediction at0 = PredictAt(net, 0.0, task);
      const Prediction at1 = PredictAt(net, 1.0, task);
      EXPECT_GT((at0.y - task.q0).cwiseAbs().maxCoeff(), 1e-3) << "q(0) = q0 by accident";
      EXPECT_GT((at1.y - task.qf).cwiseAbs().maxCoeff(), 1e-3) << "q(1) = qf by accident";
      EXPECT_GT(at0.dy.cwiseAbs().maxCoeff(), 1e-3) << "q'(0) = 0 by accident";
      EXPECT_GT(at1.dy.cwiseAbs().maxCoeff(), 1e-3) << "q'(1) = 0 by accident";
    }
  }
}

TEST(ResidualNetwork, ConstructorDefaults) {
  const ResidualNetwork net(TargetKind::kResidual, 3, {4, 5});
  EXPECT_EQ(net.kind(), TargetKind::kResidual);
  EXPECT_EQ(net.nv(), 3);
  EXPECT_EQ(net.mlp().sizes(), (std::vector<int>{8, 4, 5, 3}));
  EXPECT_EQ(net.parameters.size(), net.mlp().num_parameters());
  EXPECT_EQ(net.input.shift.size(), 8);
  EXPECT_EQ(net.input.scale.size(), 8);
  EXPECT_EQ(net.output.shift.size(), 3);
  EXPECT_EQ(net.output.scale.size(), 3);
}

TEST(Normalizer, FitMeanAndStandardDeviation) {
  std::mt19937 rng(8);
  const int rows = 200;
  Eigen::MatrixXd x(rows, 4);
  x.col(0) = Normal(rows, rng, 3.0, 2.0);
  x.col(1) = Uniform(rows, rng, -5.0, -1.0);
  x.col(2).setConstant(1.25);  // constant
  x.col(3) = Normal(rows, rng, 0.0, 1e-3);
  const Normalizer n = Normalizer::Fit(x, false);
  ASSERT_EQ(n.shift.size(), 4);
  ASSERT_EQ(n.scale.size(), 4);
  for (int c = 0; c < 4; ++c) {
    double mean = 0.0;
    for (int k = 0; k < rows; ++k) mean += x(k, c);
    mean /= rows;
    double var = 0.0;
    for (int k = 0; k < rows; ++k) var += (x(k, c) - mean) * (x(k, c) - mean);
    const double stddev = std::sqrt(var / rows);  // population standard deviation
    EXPECT_NEAR(n.shift(c), mean, 1e-12 * std::max(1.0, std::abs(mean))) << "column " << c;
    if (c == 2) {
      EXPECT_EQ(n.scale(c), 1.0) << "constant column";
      EXPECT_NEAR(n.shift(c), 1.25, 1e-15);
    } else {
      EXPECT_NEAR(n.scale(c), stddev, 1e-12 * stddev) << "column " << c;
    }
  }
  // The normalised columns have mean 0 and unit standard deviation.
  const Eigen::MatrixXd z =
      (x.rowwise() - n.shift.transpose()).array().rowwise() / n.scale.transpose().array();
  for (int c : {0, 1, 3}) {
    EXPECT_NEAR(z.col(c).mean(), 0.0, 1e-12);
    EXPECT_NEAR(std::sqrt(z.col(c).squaredNorm() / rows), 1.0, 1e-12);
  }
}

TEST(Normalizer, FitZeroShiftUsesTheRootMeanSquare) {
  std::mt19937 rng(9);
  const int rows = 150;
  Eigen::MatrixXd x(rows, 4);
  x.col(0) = Normal(rows, rng, 0.5, 0.1);
  x.col(1) = Normal(rows, rng, -2.0, 3.0);
  x.col(2).setZero();          // a joint that never moves: constant zero residual
  x.col(3).setConstant(-4.0);  // constant but not zero: RMS 4
  const Normalizer n = Normalizer::Fit(x, true);
  ASSERT_EQ(n.shift.size(), 4);
  EXPECT_EQ(n.shift, Eigen::VectorXd::Zero(4));
  for (int c : {0, 1}) {
    const double rms = std::sqrt(x.col(c).squaredNorm() / rows);
    EXPECT_NEAR(n.scale(c), rms, 1e-12 * rms) << "column " << c;
  }
  EXPECT_EQ(n.scale(2), 1.0) << "all-zero column";
  EXPECT_NEAR(n.scale(3), 4.0, 1e-12);
  // Constant columns without zero_shift: scale 1.
  const Normalizer m = Normalizer::Fit(x.rightCols(2), false);
  EXPECT_EQ(m.scale(0), 1.0);
  EXPECT_EQ(m.scale(1), 1.0);
  EXPECT_EQ(m.shift(0), 0.0);
  EXPECT_NEAR(m.shift(1), -4.0, 1e-14);
}

// PredictAlongXi (the planner's batched path) gives Predict's values and derivatives at every
// point of a batch, for both kinds, and the residual model's vanish at xi = 0 and 1.
TEST(ResidualNetwork, PredictAlongXiMatchesPredict) {
  std::mt19937 rng(5);
  for (TargetKind kind : {TargetKind::kResidual, TargetKind::kNaive}) {
    const ResidualNetwork net = RandomNetwork(kind, 3, {9, 7}, 11, 0.7);
    Mlp::ForwardModeWorkspace ws = net.mlp().MakeForwardModeWorkspace(7);
    Eigen::VectorXd x(8), base(9);
    Eigen::MatrixXd y(3, 7), dy(3, 7), ddy(3, 7);
    const double xi[7] = {0.0, 0.05, 0.3, 0.5, 0.71, 0.99, 1.0};
    for (int trial = 0; trial < 4; ++trial) {
      const Task t = RandomTask(3, rng);
      net.TaskBase(t.q0, t.qf, t.tf, x, base);
      net.PredictAlongXi(base, xi, 7, &ws, y, dy, ddy);
      for (int g = 0; g < 7; ++g) {
        const Prediction p = PredictAt(net, xi[g], t);
        const double scale = 1.0 + p.y.cwiseAbs().maxCoeff() + p.dy.cwiseAbs().maxCoeff() +
                             p.ddy.cwiseAbs().maxCoeff();
        EXPECT_LE((y.col(g) - p.y).cwiseAbs().maxCoeff(), 1e-13 * scale);
        EXPECT_LE((dy.col(g) - p.dy).cwiseAbs().maxCoeff(), 1e-13 * scale);
        EXPECT_LE((ddy.col(g) - p.ddy).cwiseAbs().maxCoeff(), 1e-13 * scale);
      }
      if (kind == TargetKind::kResidual) {
        for (int g : {0, 6}) {
          EXPECT_EQ(y.col(g).cwiseAbs().maxCoeff(), 0.0);
          EXPECT_EQ(dy.col(g).cwiseAbs().maxCoeff(), 0.0);
        }
      }
    }
  }
}

}  // namespace
}  // namespace ecotraj::learning
