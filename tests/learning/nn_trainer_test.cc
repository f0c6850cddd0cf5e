// Training the residual regressor (learning/nn_trainer.h): the objective's value against an
// independent computation and its gradient against central finite differences (with weight
// decay), a known-answer synthetic fit, early stopping keeping the best test-loss iterate,
// fine-tuning from given parameters and normalisers, determinism, the per-trajectory subsample
// and training on it, and invalid arguments.
// (Over 500 lines: every NnTrainOptions field and the subsample rule are tested here, beside the
// training they shape.)
#include "ecotraj/learning/nn_trainer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/prior.h"
#include "tests/common/options.h"

namespace ecotraj::learning {
namespace {

double Uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// A small random dataset: `trajectories` tasks, `per` samples each (both ends included), random
// residuals vanishing at the ends (the dataset's property) and q = cubic prior + residual.
ResidualDataset RandomDataset(int nv, int trajectories, int per, unsigned seed) {
  std::mt19937 rng(seed);
  ResidualDataset d;
  d.nv = nv;
  d.system = "random";
  d.robot = "random";
  const int rows = trajectories * per;
  d.inputs.resize(rows, 2 * nv + 2);
  d.residual.resize(rows, nv);
  d.q.resize(rows, nv);
  d.trajectory.resize(rows);
  int k = 0;
  for (int t = 0; t < trajectories; ++t) {
    Eigen::VectorXd q0(nv), qf(nv);
    for (int i = 0; i < nv; ++i) {
      q0(i) = Uniform(rng, -1.0, 1.0);
      qf(i) = Uniform(rng, -1.0, 1.0);
    }
    const double tf = Uniform(rng, 1.0, 3.0);
    for (int j = 0; j < per; ++j, ++k) {
      const double xi = static_cast<double>(j) / (per - 1);
      d.inputs.row(k) << xi, q0.transpose(), qf.transpose(), tf;
      const double h = ocp::CubicBlend(xi).value, s = ocp::BoundaryScaling(xi).value;
      for (int i = 0; i < nv; ++i) {
        d.residual(k, i) = s * Uniform(rng, -2.0, 2.0);
        d.q(k, i) = q0(i) + (qf(i) - q0(i)) * h + d.residual(k, i);
      }
      d.trajectory[k] = t;
    }
  }
  return d;
}

ResidualNetwork RandomNetwork(TargetKind kind, const ResidualDataset& data,
                              const std::vector<int>& hidden, unsigned seed) {
  ResidualNetwork net(kind, data.nv, hidden);
  net.input = Normalizer::Fit(data.inputs, false);
  net.output = kind == TargetKind::kResidual ? Normalizer::Fit(data.residual, true)
                                             : Normalizer::Fit(data.q, false);
  std::mt19937 rng(seed);
  std::normal_distribution<double> dist(0.0, 0.7);
  for (int j = 0; j < net.parameters.size(); ++j) net.parameters(j) = dist(rng);
  return net;
}

// L(w) = 1/(N n) sum ((prediction - target) / sigma)^2 + lambda/2 mean(W^2), from PredictBatch.
double ExpectedLoss(const ResidualNetwork& net, const ResidualDataset& data, double lambda) {
  const Eigen::MatrixXd& target = net.kind() == TargetKind::kResidual ? data.residual : data.q;
  const Eigen::MatrixXd e = (net.PredictBatch(data.inputs) - target).array().rowwise() /
                            net.output.scale.transpose().array();
  double sq = 0.0;
  for (int j : net.mlp().weight_indices()) sq += net.parameters(j) * net.parameters(j);
  return e.squaredNorm() / e.size() + 0.5 * lambda * sq / net.mlp().weight_indices().size();
}

// The gradient g of NetworkLoss at p against central differences (step 1e-5), each entry to
// 1e-6 of the larger of its own size and 1 % of the largest entry.
void ExpectGradientMatchesCentralDifferences(const ResidualNetwork& net,
                                             const ResidualDataset& data, double lambda,
                                             const Eigen::VectorXd& p, const Eigen::VectorXd& g) {
  const double h = 1e-5;
  Eigen::VectorXd q = p, fd(p.size());
  for (int j = 0; j < p.size(); ++j) {
    q(j) = p(j) + h;
    const double plus = NetworkLoss(net, data, lambda, q, nullptr);
    q(j) = p(j) - h;
    const double minus = NetworkLoss(net, data, lambda, q, nullptr);
    q(j) = p(j);
    fd(j) = (plus - minus) / (2 * h);
  }
  const double scale = fd.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 1e-3);
  ASSERT_EQ(g.size(), p.size());
  for (int j = 0; j < p.size(); ++j) {
    EXPECT_NEAR(g(j), fd(j), 1e-6 * std::max(std::abs(fd(j)), 1e-2 * scale)) << "parameter " << j;
  }
}

TEST(NnTrainer, NetworkLossValueAndGradient) {
  for (TargetKind kind : {TargetKind::kResidual, TargetKind::kNaive}) {
    for (double lambda : {0.0, 0.3}) {
      SCOPED_TRACE(::testing::Message() << TargetKindName(kind) << ", weight decay " << lambda);
      const ResidualDataset data = RandomDataset(2, 6, 9, 31);
      const ResidualNetwork net = RandomNetwork(kind, data, {7, 5}, 32);
      const Eigen::VectorXd& p = net.parameters;
      Eigen::VectorXd g;
      const double loss = NetworkLoss(net, data, lambda, p, &g);
      EXPECT_NEAR(loss, ExpectedLoss(net, data, lambda), 1e-12 * loss);
      EXPECT_EQ(NetworkLoss(net, data, lambda, p, nullptr), loss);
      ASSERT_EQ(g.size(), p.size());

      ExpectGradientMatchesCentralDifferences(net, data, lambda, p, g);
      // A gradient vector of the wrong size on input is resized, not trusted.
      Eigen::VectorXd g2 = Eigen::VectorXd::Constant(3, 7.0);
      NetworkLoss(net, data, lambda, p, &g2);
      EXPECT_EQ(g2, g);
    }
  }
}

// A dataset of several column blocks (Mlp::BlockColumns, the last one partial): the blocked value
// is the one-pass PredictBatch value and the gradient matches central finite differences.
TEST(NnTrainer, NetworkLossOverSeveralBlocks) {
  const ResidualDataset data = RandomDataset(2, 97, 37, 71);
  const ResidualNetwork net = RandomNetwork(TargetKind::kResidual, data, {7, 5}, 72);
  const int block = net.mlp().BlockColumns();
  ASSERT_GT(data.size(), 2 * block);
  ASSERT_NE(data.size() % block, 0);
  const double lambda = 0.05;
  const Eigen::VectorXd& p = net.parameters;
  Eigen::VectorXd g;
  const double loss = NetworkLoss(net, data, lambda, p, &g);
  EXPECT_NEAR(loss, ExpectedLoss(net, data, lambda), 1e-12 * loss);
  ExpectGradientMatchesCentralDifferences(net, data, lambda, p, g);
}

// The synthetic problem: nv = 1, residual = s(xi) * 0.3 sin(2 pi xi) (qf - q0).
ResidualDataset SyntheticDataset(int trajectories, int per, unsigned seed) {
  std::mt19937 rng(seed);
  ResidualDataset d;
  d.nv = 1;
  d.system = "synthetic";
  d.robot = "synthetic";
  const int rows = trajectories * per;
  d.inputs.resize(rows, 4);
  d.residual.resize(rows, 1);
  d.q.resize(rows, 1);
  d.trajectory.resize(rows);
  int k = 0;
  for (int t = 0; t < trajectories; ++t) {
    const double q0 = Uniform(rng, -0.5, 0.0), qf = Uniform(rng, 0.4, 1.0);
    const double tf = Uniform(rng, 1.0, 1.5);
    for (int j = 0; j < per; ++j, ++k) {
      const double xi = static_cast<double>(j) / (per - 1);
      d.inputs.row(k) << xi, q0, qf, tf;
      d.residual(k, 0) = ocp::BoundaryScaling(xi).value * 0.3 * std::sin(2 * M_PI * xi) * (qf - q0);
      d.q(k, 0) = q0 + (qf - q0) * ocp::CubicBlend(xi).value + d.residual(k, 0);
      d.trajectory[k] = t;
    }
  }
  return d;
}

double Rms(const Eigen::MatrixXd& m) { return std::sqrt(m.squaredNorm() / m.size()); }

// The training options of the known-answer fit (FitsASyntheticResidual): light weight decay,
// 1500 iterations, no early stopping, seed 3.
NnTrainOptions SyntheticFitOptions() {
  NnTrainOptions options;
  options.weight_decay = 1e-4;
  options.max_iterations = 1500;
  options.patience = 0;
  options.seed = 3;
  return options;
}

TEST(NnTrainer, FitsASyntheticResidual) {
  const ResidualDataset train = SyntheticDataset(40, 21, 5);
  const ResidualDataset test = SyntheticDataset(10, 33, 6);
  ResidualNetwork net(TargetKind::kResidual, 1, {20, 20});
  const NnTrainOptions options = SyntheticFitOptions();
  const NnTrainReport report = TrainNetwork(&net, train, test, options);
  const double residual_rms = Rms(test.residual);
  ASSERT_GT(residual_rms, 1e-3);
  const double test_rmse = Rms(net.PredictBatch(test.inputs) - test.residual);
  const double train_rmse = Rms(net.PredictBatch(train.inputs) - train.residual);
  RecordProperty("iterations", report.iterations);
  std::cout << "synthetic fit: " << report.iterations << " iterations, " << report.time_s
            << " s, train RMSE " << train_rmse / residual_rms << ", test RMSE "
            << test_rmse / residual_rms << " of the residual RMS; " << report.message << "\n";
  EXPECT_LT(test_rmse, 0.02 * residual_rms);
  EXPECT_LT(train_rmse, 0.02 * residual_rms);
  EXPECT_NEAR(report.test_rmse, test_rmse, 1e-12);
  EXPECT_NEAR(report.train_rmse, train_rmse, 1e-12);
  EXPECT_GT(report.iterations, 10);
  EXPECT_LE(report.iterations, options.max_iterations);
  // The trained normalisers are the training data's.
  const Normalizer in = Normalizer::Fit(train.inputs, false);
  const Normalizer out = Normalizer::Fit(train.residual, true);
  EXPECT_EQ(net.input.shift, in.shift);
  EXPECT_EQ(net.input.scale, in.scale);
  EXPECT_EQ(net.output.shift, out.shift);
  EXPECT_EQ(net.output.scale, out.scale);
  // Boundary conditions hold exactly after training too.
  Eigen::VectorXd y(1), dy(1), ddy(1);
  for (double xi : {0.0, 1.0}) {
    net.Predict(xi, Eigen::VectorXd::Constant(1, -0.2), Eigen::VectorXd::Constant(1, 0.7), 1.2, y,
                dy, ddy);
    EXPECT_LE(std::abs(y(0)), 1e-12);
    EXPECT_LE(std::abs(dy(0)), 1e-12);
  }
}

// The losses of a report: sizes, the minimum of test_loss at best_iteration, and the network
// holding that iterate.
void CheckBestIterate(const NnTrainReport& report, const ResidualNetwork& net,
                      const ResidualDataset& test) {
  ASSERT_GE(report.iterations, 1);
  EXPECT_LE(report.best_iteration, report.iterations);
  EXPECT_GE(report.best_iteration, 0);
  ASSERT_EQ(static_cast<int>(report.train_loss.size()), report.iterations + 1);
  ASSERT_EQ(report.test_loss.size(), report.train_loss.size());
  const auto min_it = std::min_element(report.test_loss.begin(), report.test_loss.end());
  EXPECT_EQ(report.test_loss[report.best_iteration], *min_it);
  EXPECT_EQ(min_it - report.test_loss.begin(), report.best_iteration)
      << "the first minimum is kept";
  // The network holds the best iterate: its test data term is test_loss[best].
  const double kept = NetworkLoss(net, test, 0.0, net.parameters, nullptr);
  EXPECT_NEAR(kept, report.test_loss[report.best_iteration], 1e-12 * kept);
}

TEST(NnTrainer, EarlyStoppingKeepsTheBestTestLossIterate) {
  const ResidualDataset train = SyntheticDataset(8, 11, 11);
  {
    // Without patience: the whole run, the best of all iterates.
    const ResidualDataset test = SyntheticDataset(4, 11, 12);
    ResidualNetwork net(TargetKind::kResidual, 1, {8});
    NnTrainOptions options;
    options.max_iterations = 60;
    options.patience = 0;
    const NnTrainReport report = TrainNetwork(&net, train, test, options);
    CheckBestIterate(report, net, test);
    EXPECT_GT(report.test_loss.front(), report.test_loss[report.best_iteration]);
  }
  {
    // A test set the training cannot fit (the residual of the opposite sign): the test loss
    // soon rises, and training stops `patience` iterations after its minimum.
    ResidualDataset test = SyntheticDataset(4, 11, 13);
    test.residual = -3.0 * test.residual;
    ResidualNetwork net(TargetKind::kResidual, 1, {8});
    NnTrainOptions options;
    options.max_iterations = 500;
    options.patience = 7;
    const NnTrainReport report = TrainNetwork(&net, train, test, options);
    CheckBestIterate(report, net, test);
    EXPECT_LT(report.iterations, options.max_iterations) << "early stopping did not trigger";
    EXPECT_EQ(report.iterations, report.best_iteration + options.patience);
    for (int k = report.best_iteration + 1; k <= report.iterations; ++k) {
      EXPECT_GE(report.test_loss[k], report.test_loss[report.best_iteration]);
    }
    // The training loss of the kept parameters is train_loss[best].
    EXPECT_NEAR(NetworkLoss(net, train, options.weight_decay, net.parameters, nullptr),
                report.train_loss[report.best_iteration],
                1e-12 * report.train_loss[report.best_iteration]);
  }
  {
    // No test set: no test losses, the last iterate is kept.
    ResidualNetwork net(TargetKind::kResidual, 1, {8});
    NnTrainOptions options;
    options.max_iterations = 30;
    const NnTrainReport report = TrainNetwork(&net, train, ResidualDataset{}, options);
    EXPECT_TRUE(report.test_loss.empty());
    ASSERT_EQ(static_cast<int>(report.train_loss.size()), report.iterations + 1);
    EXPECT_EQ(report.best_iteration, report.iterations);
    EXPECT_NEAR(NetworkLoss(net, train, options.weight_decay, net.parameters, nullptr),
                report.train_loss.back(), 1e-12 * report.train_loss.back());
    EXPECT_EQ(report.test_rmse, 0.0);
  }
}

// With test_interval k the test loss is evaluated at iterations 0, k, 2k, ... only (NaN elsewhere),
// the kept iterate is the best evaluated one, and patience counts iterations since it.
TEST(NnTrainer, TestIntervalEvaluatesEveryKthIteration) {
  const ResidualDataset train = SyntheticDataset(8, 11, 11);
  ResidualDataset test = SyntheticDataset(4, 11, 13);
  test.residual = -3.0 * test.residual;  // the test loss soon rises (as above)
  ResidualNetwork net(TargetKind::kResidual, 1, {8});
  NnTrainOptions options;
  options.max_iterations = 500;
  options.patience = 7;
  options.test_interval = 3;
  const NnTrainReport report = TrainNetwork(&net, train, test, options);
  ASSERT_EQ(report.test_loss.size(), report.train_loss.size());
  double best = std::numeric_limits<double>::infinity();
  int best_at = -1;
  for (int k = 0; k < static_cast<int>(report.test_loss.size()); ++k) {
    EXPECT_EQ(std::isnan(report.test_loss[k]), k % 3 != 0) << "iteration " << k;
    if (k % 3 == 0 && report.test_loss[k] < best) best = report.test_loss[k], best_at = k;
  }
  EXPECT_EQ(report.best_iteration, best_at);
  EXPECT_LT(report.iterations, options.max_iterations) << "early stopping did not trigger";
  EXPECT_EQ(report.iterations % 3, 0);
  EXPECT_GE(report.iterations, report.best_iteration + options.patience);
  EXPECT_LT(report.iterations, report.best_iteration + options.patience + 3);
  const double kept = NetworkLoss(net, test, 0.0, net.parameters, nullptr);
  EXPECT_NEAR(kept, best, 1e-12 * kept);
}

TEST(NnTrainer, TrainingIsDeterministicAndStartsFromTheSeededWeights) {
  const ResidualDataset train = SyntheticDataset(6, 11, 21);
  const ResidualDataset test = SyntheticDataset(3, 11, 22);
  NnTrainOptions options;
  options.max_iterations = 40;
  options.seed = 9;
  ResidualNetwork a(TargetKind::kResidual, 1, {6, 6}), b(TargetKind::kResidual, 1, {6, 6});
  b.parameters.setConstant(0.123);  // ignored without fine_tune
  const NnTrainReport ra = TrainNetwork(&a, train, test, options);
  const NnTrainReport rb = TrainNetwork(&b, train, test, options);
  EXPECT_EQ(a.parameters, b.parameters);
  EXPECT_EQ(ra.train_loss, rb.train_loss);
  // Iteration 0 is the loss of InitialParameters(seed) with the fitted normalisers.
  ResidualNetwork fresh(TargetKind::kResidual, 1, {6, 6});
  fresh.input = Normalizer::Fit(train.inputs, false);
  fresh.output = Normalizer::Fit(train.residual, true);
  const Eigen::VectorXd initial = fresh.mlp().InitialParameters(options.seed);
  ASSERT_FALSE(ra.train_loss.empty());
  EXPECT_NEAR(ra.train_loss[0], NetworkLoss(fresh, train, options.weight_decay, initial, nullptr),
              1e-12 * ra.train_loss[0]);
  EXPECT_NEAR(ra.test_loss[0], NetworkLoss(fresh, test, 0.0, initial, nullptr),
              1e-12 * ra.test_loss[0]);
  // Training lowers the objective.
  EXPECT_LT(ra.train_loss.back(), ra.train_loss.front());
}

TEST(NnTrainer, FineTuneStartsFromTheGivenParametersAndKeepsTheNormalisers) {
  for (TargetKind kind : {TargetKind::kResidual, TargetKind::kNaive}) {
    SCOPED_TRACE(TargetKindName(kind));
    const ResidualDataset train = SyntheticDataset(6, 11, 31);
    const ResidualDataset test = SyntheticDataset(3, 11, 32);
    ResidualNetwork net(kind, 1, {6});
    NnTrainOptions options;
    options.max_iterations = 25;
    TrainNetwork(&net, train, test, options);
    const Normalizer input = net.input, output = net.output;
    const Eigen::VectorXd before = net.parameters;

    // Fine-tune on data with other statistics (fitted normalisers would differ).
    ResidualDataset other = SyntheticDataset(5, 15, 33);
    other.inputs.col(3).array() += 0.7;
    other.residual *= 1.5;
    other.q.array() += 0.2;
    ASSERT_NE(Normalizer::Fit(other.inputs, false).shift, input.shift);
    options.fine_tune = true;
    options.max_iterations = 15;
    options.seed = 12345;  // ignored
    const NnTrainReport report = TrainNetwork(&net, other, test, options);
    ASSERT_FALSE(report.train_loss.empty());
    ResidualNetwork start = net;
    start.parameters = before;
    start.input = input;
    start.output = output;
    const double initial = NetworkLoss(start, other, options.weight_decay, before, nullptr);
    EXPECT_NEAR(report.train_loss[0], initial, 1e-12 * initial);
    EXPECT_NEAR(report.test_loss[0], NetworkLoss(start, test, 0.0, before, nullptr),
                1e-12 * report.test_loss[0]);
    EXPECT_EQ(net.input.shift, input.shift);
    EXPECT_EQ(net.input.scale, input.scale);
    EXPECT_EQ(net.output.shift, output.shift);
    EXPECT_EQ(net.output.scale, output.scale);
    EXPECT_LE(report.train_loss.back(), report.train_loss.front());
  }
}

template <typename F>
void ExpectInvalidArgument(F&& f, const char* what) {
  try {
    f();
    ADD_FAILURE() << what << ": no ecotraj::InvalidArgument";
  } catch (const ecotraj::InvalidArgument&) {
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": not ecotraj::InvalidArgument: " << e.what();
  }
}

TEST(NnTrainer, InvalidArgumentsThrow) {
  const ResidualDataset train = SyntheticDataset(3, 6, 41);
  const ResidualDataset test = SyntheticDataset(2, 6, 42);
  const ResidualDataset two_joints = RandomDataset(2, 3, 6, 43);
  auto train_with = [&](const NnTrainOptions& o, const ResidualDataset& tr,
                        const ResidualDataset& te) {
    ResidualNetwork net(TargetKind::kResidual, 1, {4});
    TrainNetwork(&net, tr, te, o);
  };
  NnTrainOptions ok;
  ok.max_iterations = 2;
  NnTrainOptions o = ok;
  o.weight_decay = -1e-3;
  ExpectInvalidArgument([&] { train_with(o, train, test); }, "negative weight decay");
  o = ok;
  o.weight_decay = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalidArgument([&] { train_with(o, train, test); }, "NaN weight decay");
  o = ok;
  o.max_iterations = 0;
  ExpectInvalidArgument([&] { train_with(o, train, test); }, "max_iterations 0");
  o = ok;
  o.patience = -1;
  ExpectInvalidArgument([&] { train_with(o, train, test); }, "negative patience");
  o = ok;
  o.max_samples_per_trajectory = -1;
  ExpectInvalidArgument([&] { train_with(o, train, test); }, "max_samples_per_trajectory -1");
  o = ok;
  o.test_interval = 0;
  ExpectInvalidArgument([&] { train_with(o, train, test); }, "test_interval 0");
  o = ok;
  o.lbfgs_rank = 0;
  ExpectInvalidArgument([&] { train_with(o, train, test); }, "lbfgs_rank 0");
  ExpectInvalidArgument([&] { train_with(ok, ResidualDataset{}, test); }, "empty training set");
  ExpectInvalidArgument([&] { train_with(ok, two_joints, test); }, "training set nv 2");
  ExpectInvalidArgument([&] { train_with(ok, train, two_joints); }, "test set nv 2");
  // A valid call goes through.
  EXPECT_NO_THROW(train_with(ok, train, test));
}

// The subsample's contract: ascending rows, min(K, m) rows of each trajectory, exactly one row in
// each of the K strata of a trajectory's xi-ordered rows, the same rows for the same seed.
TEST(NnTrainer, SubsampleTrajectoriesDrawsOneRowPerStratum) {
  ResidualDataset data = RandomDataset(2, 5, 23, 61);
  // Trajectory 3 gets only 4 rows, trajectory 1 has its rows in reverse xi order, and the ids are
  // not contiguous.
  std::vector<int> rows;
  for (int k = 0; k < data.size(); ++k) {
    if (data.trajectory[k] != 3 || k % 23 < 4) rows.push_back(k);
  }
  data = data.Subset(rows);
  for (int k = 0; k < data.size(); ++k) {
    if (data.trajectory[k] == 1) data.inputs(k, 0) = 1.0 - data.inputs(k, 0);
    data.trajectory[k] = 10 * data.trajectory[k] + 7;
  }
  for (int K : {1, 4, 5, 7, 22, 23, 40}) {
    for (unsigned seed : {1u, 2u}) {
      SCOPED_TRACE(::testing::Message() << "K " << K << ", seed " << seed);
      const std::vector<int> kept = SubsampleTrajectories(data, K, seed);
      EXPECT_EQ(kept, SubsampleTrajectories(data, K, seed)) << "not deterministic";
      ASSERT_TRUE(std::is_sorted(kept.begin(), kept.end()));
      EXPECT_EQ(std::adjacent_find(kept.begin(), kept.end()), kept.end()) << "a row twice";
      for (int id = 0; id < 5; ++id) {
        std::vector<int> all;  // the trajectory's rows ordered by xi
        for (int k = 0; k < data.size(); ++k) {
          if (data.trajectory[k] == 10 * id + 7) all.push_back(k);
        }
        std::sort(all.begin(), all.end(),
                  [&](int a, int b) { return data.inputs(a, 0) < data.inputs(b, 0); });
        const int m = static_cast<int>(all.size());
        std::vector<int> position;  // xi-order positions of the kept rows
        for (int p = 0; p < m; ++p) {
          if (std::binary_search(kept.begin(), kept.end(), all[p])) position.push_back(p);
        }
        ASSERT_EQ(static_cast<int>(position.size()), std::min(K, m)) << "trajectory " << id;
        if (m <= K) continue;
        for (int j = 0; j < K; ++j) {
          EXPECT_GE(position[j], j * m / K) << "trajectory " << id << ", stratum " << j;
          EXPECT_LT(position[j], (j + 1) * m / K) << "trajectory " << id << ", stratum " << j;
        }
      }
    }
  }
  // Another seed draws other rows; K = 0 keeps everything.
  EXPECT_NE(SubsampleTrajectories(data, 5, 1), SubsampleTrajectories(data, 5, 2));
  const std::vector<int> all = SubsampleTrajectories(data, 0, 1);
  ASSERT_EQ(static_cast<int>(all.size()), data.size());
  for (int k = 0; k < data.size(); ++k) EXPECT_EQ(all[k], k);
  // Invalid input.
  ExpectInvalidArgument([&] { SubsampleTrajectories(data, -1, 1); }, "K = -1");
  ResidualDataset no_ids = data;
  no_ids.trajectory.pop_back();
  ExpectInvalidArgument([&] { SubsampleTrajectories(no_ids, 3, 1); }, "missing trajectory id");
}

// Training on 11 of the 21 rows per trajectory of the known-answer problem still fits the
// residual (the whole training set fits to 2 %, FitsASyntheticResidual): the data term runs over
// the subsample, the normalisers and the reported RMSEs are the whole sets'.
TEST(NnTrainer, TrainingOnATrajectorySubsampleFitsTheSyntheticResidual) {
  const ResidualDataset train = SyntheticDataset(40, 21, 5);
  const ResidualDataset test = SyntheticDataset(10, 33, 6);
  ResidualNetwork net(TargetKind::kResidual, 1, {20, 20});
  NnTrainOptions options = SyntheticFitOptions();
  options.max_samples_per_trajectory = 11;
  const NnTrainReport report = TrainNetwork(&net, train, test, options);
  EXPECT_EQ(report.train_samples, 40 * 11);
  const double residual_rms = Rms(test.residual);
  ASSERT_GT(residual_rms, 1e-3);
  const double test_rmse = Rms(net.PredictBatch(test.inputs) - test.residual);
  const double train_rmse = Rms(net.PredictBatch(train.inputs) - train.residual);
  std::cout << "subsample fit: " << report.iterations << " iterations, train RMSE "
            << train_rmse / residual_rms << ", test RMSE " << test_rmse / residual_rms
            << " of the residual RMS\n";
  EXPECT_LT(test_rmse, 0.03 * residual_rms);
  EXPECT_NEAR(report.train_rmse, train_rmse, 1e-12) << "not the whole training set's RMSE";
  EXPECT_NEAR(report.test_rmse, test_rmse, 1e-12);
  // The normalisers are the whole training set's.
  EXPECT_EQ(net.input.shift, Normalizer::Fit(train.inputs, false).shift);
  EXPECT_EQ(net.output.scale, Normalizer::Fit(train.residual, true).scale);
  // The objective is the one over the subsample: iteration 0 is its loss at the seeded weights.
  ResidualNetwork fresh = net;
  const ResidualDataset used =
      train.Subset(SubsampleTrajectories(train, options.max_samples_per_trajectory, options.seed));
  const Eigen::VectorXd initial = fresh.mlp().InitialParameters(options.seed);
  EXPECT_NEAR(report.train_loss[0],
              NetworkLoss(fresh, used, options.weight_decay, initial, nullptr),
              1e-12 * report.train_loss[0]);
  // Without subsampling every row is used.
  NnTrainOptions full = options;
  full.max_samples_per_trajectory = 0;
  full.max_iterations = 2;
  EXPECT_EQ(TrainNetwork(&fresh, train, test, full).train_samples, train.size());
}

// Exit code of running `f` in a death-test child: 0 for ecotraj::InvalidArgument, 1 when nothing
// is thrown, 2 for another exception (a crash shows as a signal).
template <typename F>
void ExitCodeOfTraining(F&& f) {
  try {
    f();
  } catch (const ecotraj::InvalidArgument&) {
    std::exit(0);
  } catch (...) {
    std::exit(2);
  }
  std::exit(1);
}

// Datasets whose matrices disagree with each other or with nv, and fine-tuning a network whose
// parameters or normalisers have the wrong size, are "mismatched sizes" too. Each case runs in a
// child process (a missing check is undefined behaviour in a Release build: it may crash).
TEST(NnTrainerDeathTest, MismatchedMatrixSizesThrow) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const ResidualDataset train = SyntheticDataset(3, 6, 51);
  const ResidualDataset test = SyntheticDataset(2, 6, 52);
  NnTrainOptions ok;
  ok.max_iterations = 3;
  auto run = [&](ResidualDataset tr, ResidualDataset te, NnTrainOptions o, TargetKind kind,
                 int bad_parameters, int bad_input_normaliser) {
    ResidualNetwork net(kind, 1, {4});
    if (bad_parameters) net.parameters = Eigen::VectorXd::Zero(bad_parameters);
    if (bad_input_normaliser) {
      net.input.shift = Eigen::VectorXd::Zero(bad_input_normaliser);
      net.input.scale = Eigen::VectorXd::Ones(bad_input_normaliser);
    }
    ExitCodeOfTraining([&] { TrainNetwork(&net, tr, te, o); });
  };
  const TargetKind kR = TargetKind::kResidual;
  ResidualDataset short_residual = train;
  short_residual.residual = train.residual.topRows(train.size() - 3);
  EXPECT_EXIT(run(short_residual, test, ok, kR, 0, 0), ::testing::ExitedWithCode(0), "")
      << "train.residual has fewer rows than train.inputs";
  ResidualDataset wide_inputs = train;
  wide_inputs.inputs = Eigen::MatrixXd::Ones(train.size(), 6);
  EXPECT_EXIT(run(wide_inputs, test, ok, kR, 0, 0), ::testing::ExitedWithCode(0), "")
      << "train.inputs has 6 columns for nv = 1";
  ResidualDataset wide_residual = train;
  wide_residual.residual = Eigen::MatrixXd::Ones(train.size(), 2);
  EXPECT_EXIT(run(wide_residual, test, ok, kR, 0, 0), ::testing::ExitedWithCode(0), "")
      << "train.residual has 2 columns for nv = 1";
  ResidualDataset short_q = test;
  short_q.q = test.q.topRows(2);
  EXPECT_EXIT(run(train, short_q, ok, TargetKind::kNaive, 0, 0), ::testing::ExitedWithCode(0), "")
      << "test.q has fewer rows than test.inputs (naive model)";
  NnTrainOptions fine = ok;
  fine.fine_tune = true;
  EXPECT_EXIT(run(train, test, fine, kR, 5, 0), ::testing::ExitedWithCode(0), "")
      << "fine-tuning 5 parameters of a network with 25";
  EXPECT_EXIT(run(train, test, fine, kR, 0, 2), ::testing::ExitedWithCode(0), "")
      << "fine-tuning with an input normaliser of 2 columns for 4 inputs";
}

}  // namespace
}  // namespace ecotraj::learning

namespace ecotraj::learning {
namespace {

TEST(NnTrainOptions, IsValidNamesTheBadField) {
  std::string error;
  EXPECT_TRUE(NnTrainOptions{}.IsValid(&error)) << error;
  EXPECT_TRUE(NnTrainOptions{}.IsValid(nullptr));
  test::ExpectEachRefused<NnTrainOptions>({
      {"weight_decay", [](NnTrainOptions* o) { o->weight_decay = -1; }},
      {"weight_decay", [](NnTrainOptions* o) { o->weight_decay = std::nan(""); }},
      {"weight_decay", [](NnTrainOptions* o) { o->weight_decay = HUGE_VAL; }},
      {"max_iterations", [](NnTrainOptions* o) { o->max_iterations = 0; }},
      {"patience", [](NnTrainOptions* o) { o->patience = -5; }},
      {"test_interval", [](NnTrainOptions* o) { o->test_interval = -3; }},
      {"lbfgs_rank", [](NnTrainOptions* o) { o->lbfgs_rank = 0; }},
      {"max_samples_per_trajectory", [](NnTrainOptions* o) { o->max_samples_per_trajectory = -2; }},
  });
}

}  // namespace
}  // namespace ecotraj::learning
