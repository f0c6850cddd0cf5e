// The NN trainer's energy term (learning/nn_trainer.h): the share it reports against the energy
// of prior + residual computed here from the network's one-point prediction and the inverse
// dynamics, its known answers (zero parameters: the prior, share 0, term mu), the objective's
// gradient with it against central finite differences on every shipped robot, training with it
// raising the share the member's own plan reaches, and its invalid arguments.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/learning/nn_trainer.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {
namespace {

double Uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// `trajectories` random tasks of `per` rows each, random residuals vanishing at the ends, and a
// random positive OCP saving per trajectory.
ResidualDataset RandomDataset(int nv, int trajectories, int per, unsigned seed) {
  std::mt19937 rng(seed);
  ResidualDataset d;
  d.nv = nv;
  const int rows = trajectories * per;
  d.inputs.resize(rows, 2 * nv + 2);
  d.residual.resize(rows, nv);
  d.q.resize(rows, nv);
  d.trajectory.resize(rows);
  for (int t = 0, k = 0; t < trajectories; ++t) {
    Eigen::VectorXd q0(nv), qf(nv), amplitude(nv);
    for (int i = 0; i < nv; ++i) {
      q0(i) = Uniform(rng, -1.5, 1.5);
      qf(i) = Uniform(rng, -1.5, 1.5);
      amplitude(i) = Uniform(rng, -1.0, 1.0);
    }
    const double tf = Uniform(rng, 1.0, 2.5);
    for (int j = 0; j < per; ++j, ++k) {
      const double xi = static_cast<double>(j) / (per - 1);
      d.inputs.row(k) << xi, q0.transpose(), qf.transpose(), tf;
      const double h = ocp::CubicBlend(xi).value, s = ocp::BoundaryScaling(xi).value;
      for (int i = 0; i < nv; ++i) {
        d.residual(k, i) = s * amplitude(i) * (1.0 + xi);
        d.q(k, i) = q0(i) + (qf(i) - q0(i)) * h + d.residual(k, i);
      }
      d.trajectory[k] = 10 + 3 * t;  // ids need not be 0..m-1
    }
    d.saving_j[10 + 3 * t] = Uniform(rng, 0.5, 2.0);
  }
  return d;
}

ResidualNetwork FittedNetwork(const ResidualDataset& d, std::vector<int> hidden, unsigned seed,
                              double scale) {
  ResidualNetwork net(TargetKind::kResidual, d.nv, hidden);
  net.input = Normalizer::Fit(d.inputs, false);
  net.output = Normalizer::Fit(d.residual, true);
  net.parameters = scale * net.mlp().InitialParameters(seed);
  std::mt19937 rng(seed);
  for (int j = 0; j < net.parameters.size(); ++j) net.parameters(j) += 0.05 * Uniform(rng, -1, 1);
  return net;
}

// Sum over the tasks of `d` of the joule and friction parts of the energy of the prior plus
// (with_residual) the network's prediction, at the rule's Gauss nodes; computed from
// ResidualNetwork::Predict and Rnea.
double ReferenceEnergy(const ResidualNetwork& net, const ResidualDataset& d,
                       const dynamics::Model& model, int intervals, bool with_residual) {
  const int n = d.nv, nodes = ocp::kEnergyGaussPoints * intervals;
  Eigen::VectorXd xi(nodes), w(nodes);
  ocp::EnergyQuadrature(0.0, 1.0, intervals, xi, w);
  dynamics::Data data(model);
  std::set<int> seen;
  double total = 0.0;
  for (int r = 0; r < d.size(); ++r) {
    if (!seen.insert(d.trajectory[r]).second) continue;
    const Eigen::VectorXd q0 = d.inputs.row(r).segment(1, n).transpose();
    const Eigen::VectorXd qf = d.inputs.row(r).segment(1 + n, n).transpose();
    const double tf = d.inputs(r, 2 * n + 1);
    for (int g = 0; g < nodes; ++g) {
      Eigen::VectorXd y = Eigen::VectorXd::Zero(n), dy = y, ddy = y;
      if (with_residual) net.Predict(xi(g), q0, qf, tf, y, dy, ddy);
      const ocp::Derivatives2 h = ocp::CubicBlend(xi(g));
      const Eigen::VectorXd q = q0 + h.value * (qf - q0) + y;
      const Eigen::VectorXd v = (h.d1 * (qf - q0) + dy) / tf;
      const Eigen::VectorXd a = (h.d2 * (qf - q0) + ddy) / (tf * tf);
      const Eigen::VectorXd u = dynamics::Rnea(model, data, q, v, a);
      double power = v.dot(data.tau_friction);
      for (int i = 0; i < n; ++i) power += model.actuators[i].r * u(i) * u(i);
      total += w(g) * tf * power;
    }
  }
  return total;
}

double TotalSaving(const ResidualDataset& d) {
  double s = 0.0;
  for (const auto& [id, saving] : d.saving_j) s += saving;
  return s;
}

// Sets each trajectory's OCP saving to `fraction` of its prior's energy (a realistic size).
void SetSavings(ResidualDataset* d, const dynamics::Model& model, double fraction) {
  const ResidualNetwork unused(TargetKind::kResidual, d->nv, {1});
  for (auto& [id, saving] : d->saving_j) {
    std::vector<int> rows;
    for (int r = 0; r < d->size(); ++r) {
      if (d->trajectory[r] == id) rows.push_back(r);
    }
    saving = fraction * std::abs(ReferenceEnergy(unused, d->Subset(rows), model, 2, false));
  }
}

// The objective's analytic gradient against central differences (step 1e-5), each entry within
// 1e-5 of max(|fd|, 1e-2 max |fd|); at most five failures are listed.
void ExpectObjectiveGradientMatches(const ResidualNetwork& net, const ResidualDataset& d,
                                    const NnTrainOptions& o) {
  Eigen::VectorXd g;
  NetworkObjective(net, d, o, net.parameters, &g);
  const int m = static_cast<int>(net.parameters.size());
  Eigen::VectorXd fd(m), p = net.parameters;
  const double h = 1e-5;
  for (int j = 0; j < m; ++j) {
    p(j) = net.parameters(j) + h;
    const double plus = NetworkObjective(net, d, o, p, nullptr);
    p(j) = net.parameters(j) - h;
    const double minus = NetworkObjective(net, d, o, p, nullptr);
    p(j) = net.parameters(j);
    fd(j) = (plus - minus) / (2 * h);
  }
  const double scale = fd.cwiseAbs().maxCoeff();
  int bad = 0;
  for (int j = 0; j < m; ++j) {
    if (std::abs(g(j) - fd(j)) > 1e-5 * std::max(std::abs(fd(j)), 1e-2 * scale) && ++bad <= 5) {
      ADD_FAILURE() << "parameter " << j << ": analytic " << g(j) << ", finite differences "
                    << fd(j);
    }
  }
  EXPECT_EQ(bad, 0);
}

const std::vector<std::string> kRobots = {"pendulum", "scara", "ur5e"};

TEST(NnEnergyTerm, ShareIsThePlansEnergyComputedIndependently) {
  for (const std::string& name : kRobots) {
    SCOPED_TRACE(name);
    const dynamics::Robot robot = dynamics::LoadRobot(name);
    const int n = robot.model.nv();
    const ResidualDataset d = RandomDataset(n, 4, 6, 3);
    for (int intervals : {1, 3}) {
      NnTrainOptions o;
      o.energy_model = &robot.model;
      o.energy_intervals = intervals;
      const ResidualNetwork net = FittedNetwork(d, {7, 5}, 11, 0.8);
      const double prior = ReferenceEnergy(net, d, robot.model, intervals, false);
      const double energy = ReferenceEnergy(net, d, robot.model, intervals, true);
      ASSERT_GT(std::abs(prior - energy), 1e-5 * std::abs(prior));  // the residual matters
      const double share = NetworkEnergyShare(net, d, o);
      EXPECT_NEAR(share, (prior - energy) / TotalSaving(d),
                  1e-10 * std::max(1.0, std::abs(prior) / TotalSaving(d)))
          << intervals << " intervals";

      // Zero parameters: the network's residual is zero, the plan is the prior: share 0, and
      // the term adds exactly mu to the data-only objective.
      ResidualNetwork zero = net;
      zero.parameters.setZero();
      EXPECT_EQ(NetworkEnergyShare(zero, d, o), 0.0);
      NnTrainOptions with = o, without = o;
      with.energy_weight = 0.75;
      without.energy_weight = 0.0;
      EXPECT_NEAR(NetworkObjective(zero, d, with, zero.parameters, nullptr) -
                      NetworkObjective(zero, d, without, zero.parameters, nullptr),
                  0.75, 1e-12);
    }
  }
}

TEST(NnEnergyTerm, ObjectiveGradientMatchesCentralFiniteDifferences) {
  for (const std::string& name : kRobots) {
    SCOPED_TRACE(name);
    const dynamics::Robot robot = dynamics::LoadRobot(name);
    const int n = robot.model.nv();
    ResidualDataset d = RandomDataset(n, 3, 5, 17);
    SetSavings(&d, robot.model, 0.05);
    const ResidualNetwork net = FittedNetwork(d, {6, 5}, 5, 0.7);
    NnTrainOptions o;
    o.weight_decay = 1e-2;
    o.energy_weight = 0.6;
    o.energy_intervals = 1;
    o.energy_model = &robot.model;
    Eigen::VectorXd g;
    NetworkObjective(net, d, o, net.parameters, &g);
    Eigen::VectorXd data_only;
    NnTrainOptions off = o;
    off.energy_weight = 0.0;
    NetworkObjective(net, d, off, net.parameters, &data_only);
    ASSERT_GT((g - data_only).cwiseAbs().maxCoeff(), 1e-3 * data_only.cwiseAbs().maxCoeff());
    ExpectObjectiveGradientMatches(net, d, o);
  }
}

// On data whose residuals are not the optimum's, training with the energy term reaches a larger
// share of the saving (its own plan's energy) than the data term alone, and reports it.
TEST(NnEnergyTerm, TrainingWithItRaisesTheShare) {
  const dynamics::Robot robot = dynamics::LoadRobot("scara");
  ResidualDataset d = RandomDataset(robot.model.nv(), 6, 11, 23);
  SetSavings(&d, robot.model, 0.05);
  NnTrainOptions o;
  o.max_iterations = 150;
  o.patience = 0;
  o.weight_decay = 1e-3;
  o.energy_model = &robot.model;
  ResidualNetwork plain(TargetKind::kResidual, d.nv, {8, 8});
  const NnTrainReport data_only = TrainNetwork(&plain, d, ResidualDataset{}, o);
  EXPECT_TRUE(std::isnan(data_only.train_share));
  const double plain_share = NetworkEnergyShare(plain, d, o);
  o.energy_weight = 1.0;
  ResidualNetwork energetic(TargetKind::kResidual, d.nv, {8, 8});
  const NnTrainReport with = TrainNetwork(&energetic, d, ResidualDataset{}, o);
  EXPECT_EQ(with.train_share, NetworkEnergyShare(energetic, d, o));
  EXPECT_TRUE(std::isnan(with.test_share));  // no test set
  EXPECT_GT(with.train_share, plain_share + 0.05)
      << "data only " << plain_share << ", with the energy term " << with.train_share;
  // The data term still shapes it: its RMSE stays within a few times the data-only one.
  EXPECT_LT(with.train_rmse, 5.0 * data_only.train_rmse + 0.05);
}

// energy_tasks = K: the term over K of the tasks, drawn by the seed; K at least the task count is
// every task.
TEST(NnEnergyTerm, ASubsetOfTasksIsTheTermOfThoseTasks) {
  const dynamics::Robot robot = dynamics::LoadRobot("scara");
  ResidualDataset d = RandomDataset(robot.model.nv(), 5, 6, 41);
  SetSavings(&d, robot.model, 0.05);
  const ResidualNetwork net = FittedNetwork(d, {5}, 2, 0.8);
  NnTrainOptions o;
  o.energy_model = &robot.model;
  o.energy_intervals = 1;
  auto term = [&](const ResidualDataset& data, int tasks, unsigned seed) {
    NnTrainOptions with = o, without = o;
    with.energy_weight = 1.0;
    with.energy_tasks = tasks;
    with.seed = seed;
    return NetworkObjective(net, data, with, net.parameters, nullptr) -
           NetworkObjective(net, data, without, net.parameters, nullptr);
  };
  EXPECT_EQ(term(d, 5, 1), term(d, 0, 1));
  EXPECT_EQ(term(d, 50, 3), term(d, 0, 1));
  // Each single-task term, from the trajectory's rows alone.
  std::vector<double> single;
  for (const auto& [id, saving] : d.saving_j) {
    std::vector<int> rows;
    for (int r = 0; r < d.size(); ++r) {
      if (d.trajectory[r] == id) rows.push_back(r);
    }
    single.push_back(term(d.Subset(rows), 0, 1));
  }
  std::set<int> drawn;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const double one = term(d, 1, seed);
    int match = -1;
    for (size_t k = 0; k < single.size(); ++k) {
      if (std::abs(one - single[k]) <= 1e-12 * std::max(1.0, std::abs(one))) match = k;
    }
    EXPECT_GE(match, 0) << "seed " << seed << ": " << one << " is no single task's term";
    drawn.insert(match);
  }
  EXPECT_GE(drawn.size(), 3u) << "the seed draws the task";
}

// Tasks between the data's (energy_unlabelled_tasks): zero parameters still give exactly mu (each
// plan is its prior), the gradient still matches finite differences, the tasks are drawn by the
// seed, and the reported share stays over the labelled tasks.
TEST(NnEnergyTerm, UnlabelledTasksBetweenTheData) {
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  const int n = robot.model.nv();
  ResidualDataset d = RandomDataset(n, 3, 5, 8);
  SetSavings(&d, robot.model, 0.05);
  const ResidualNetwork net = FittedNetwork(d, {5, 4}, 9, 0.7);
  NnTrainOptions o;
  o.energy_model = &robot.model;
  o.energy_intervals = 1;
  o.energy_weight = 0.8;
  o.energy_unlabelled_tasks = 4;
  NnTrainOptions off = o;
  off.energy_weight = 0.0;
  ResidualNetwork zero = net;
  zero.parameters.setZero();
  EXPECT_NEAR(NetworkObjective(zero, d, o, zero.parameters, nullptr) -
                  NetworkObjective(zero, d, off, zero.parameters, nullptr),
              0.8, 1e-12);
  const auto term = [&](const NnTrainOptions& with) {
    return NetworkObjective(net, d, with, net.parameters, nullptr) -
           NetworkObjective(net, d, off, net.parameters, nullptr);
  };
  NnTrainOptions labelled_only = o, other_seed = o;
  labelled_only.energy_unlabelled_tasks = 0;
  other_seed.seed = 2;
  EXPECT_NE(term(o), term(labelled_only));
  EXPECT_NE(term(o), term(other_seed));
  EXPECT_EQ(term(o), term(o));  // deterministic for a seed

  ExpectObjectiveGradientMatches(net, d, o);

  // Training with them reports the share over the labelled tasks (as NetworkEnergyShare).
  NnTrainOptions train = o;
  train.max_iterations = 5;
  train.patience = 0;
  ResidualNetwork trained(TargetKind::kResidual, n, {5, 4});
  const NnTrainReport r = TrainNetwork(&trained, d, ResidualDataset{}, train);
  EXPECT_EQ(r.train_share, NetworkEnergyShare(trained, d, train));
}

TEST(NnEnergyTerm, InvalidArgumentsAreNamed) {
  const dynamics::Robot robot = dynamics::LoadRobot("scara");
  const ResidualDataset d = RandomDataset(robot.model.nv(), 2, 4, 1);
  ResidualNetwork net = FittedNetwork(d, {4}, 1, 1.0);
  auto expect_throw = [&](const ResidualNetwork& network, const ResidualDataset& data,
                          const NnTrainOptions& o, const std::string& needle) {
    try {
      NetworkObjective(network, data, o, network.parameters, nullptr);
      ADD_FAILURE() << "no exception; expected one naming " << needle;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  NnTrainOptions o;
  o.energy_weight = 1.0;
  expect_throw(net, d, o, "energy_model");  // no model
  o.energy_model = &robot.model;
  for (double bad : {-1.0, std::numeric_limits<double>::quiet_NaN()}) {
    NnTrainOptions b = o;
    b.energy_weight = bad;
    expect_throw(net, d, b, "energy_weight");
  }
  NnTrainOptions negative_unlabelled = o;
  negative_unlabelled.energy_unlabelled_tasks = -1;
  expect_throw(net, d, negative_unlabelled, "energy_unlabelled_tasks");
  NnTrainOptions negative_tasks = o;
  negative_tasks.energy_tasks = -1;
  expect_throw(net, d, negative_tasks, "energy_tasks");
  NnTrainOptions zero_intervals = o;
  zero_intervals.energy_intervals = 0;
  expect_throw(net, d, zero_intervals, "energy_intervals");
  ResidualDataset unknown = d;
  unknown.saving_j.erase(unknown.saving_j.begin());
  expect_throw(net, unknown, o, "saving of trajectory 10");
  ResidualDataset no_saving = d;
  for (auto& [id, s] : no_saving.saving_j) s = 0.0;
  expect_throw(net, no_saving, o, "positive sum");
  ResidualNetwork naive(TargetKind::kNaive, d.nv, {4});
  naive.input = net.input;
  naive.output = Normalizer::Fit(d.q, false);
  naive.parameters = naive.mlp().InitialParameters(1);
  expect_throw(naive, d, o, "residual models");
  const dynamics::Robot other = dynamics::LoadRobot("pendulum");
  NnTrainOptions wrong = o;
  wrong.energy_model = &other.model;
  expect_throw(net, d, wrong, "joints");
  // Without the term, a naive network and a dataset without savings are fine.
  NnTrainOptions off = o;
  off.energy_weight = 0.0;
  EXPECT_NO_THROW(NetworkObjective(naive, no_saving, off, naive.parameters, nullptr));
}

}  // namespace
}  // namespace ecotraj::learning
