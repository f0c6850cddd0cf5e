#include "ecotraj/learning/nn_trainer.h"

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>
#include <ceres/iteration_callback.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {
namespace {

// Normalised inputs (columns), targets and per-sample multipliers of a dataset for a network.
struct Batch {
  Eigen::MatrixXd x;     // d x N
  Eigen::MatrixXd t;     // n x N
  Eigen::RowVectorXd m;  // 1 x N
};

Batch MakeBatch(const ResidualNetwork& net, const ResidualDataset& data) {
  Batch b;
  b.x = ((data.inputs.rowwise() - net.input.shift.transpose()).array().rowwise() /
         net.input.scale.transpose().array())
            .transpose();
  const Eigen::MatrixXd& target = net.kind() == TargetKind::kResidual ? data.residual : data.q;
  b.t = ((target.rowwise() - net.output.shift.transpose()).array().rowwise() /
         net.output.scale.transpose().array())
            .transpose();
  b.m.resize(data.size());
  for (int k = 0; k < data.size(); ++k) {
    b.m(k) =
        net.kind() == TargetKind::kResidual ? ocp::BoundaryScaling(data.inputs(k, 0)).value : 1.0;
  }
  return b;
}

// Workspace of the blocked data term.
struct Scratch {
  Mlp::Workspace ws;
  Eigen::MatrixXd y, e;
};

// Data term (mean squared error in normalised units) and, optionally, its gradient (accumulated
// into `gradient`), in column blocks of Mlp::BlockColumns().
double DataLoss(const Mlp& mlp, const Batch& b, const double* params, Scratch* s,
                double* gradient) {
  const Eigen::Map<const Eigen::VectorXd> p(params, mlp.num_parameters());
  const double count = static_cast<double>(b.t.size());
  const int n = static_cast<int>(b.x.cols()), block = mlp.BlockColumns();
  double sum = 0.0;
  for (int c = 0; c < n; c += block) {
    const int cols = std::min(block, n - c);
    mlp.Forward(p, b.x.middleCols(c, cols), &s->ws, &s->y);
    s->e.resize(b.t.rows(), cols);
    s->e.noalias() =
        (s->y.array().rowwise() * b.m.segment(c, cols).array()).matrix() - b.t.middleCols(c, cols);
    sum += s->e.squaredNorm();
    if (gradient) {
      Eigen::Map<Eigen::VectorXd> g(gradient, mlp.num_parameters());
      // dL/dy = 2/count * m * e.
      s->e.array().rowwise() *= (2.0 / count) * b.m.segment(c, cols).array();
      mlp.Backward(p, s->e, &s->ws, g);
    }
  }
  return sum / count;
}

class Objective : public ceres::FirstOrderFunction {
 public:
  Objective(const Mlp& mlp, const Batch& batch, double weight_decay)
      : mlp_(mlp), batch_(batch), decay_(weight_decay) {}
  bool Evaluate(const double* params, double* cost, double* gradient) const override {
    if (gradient) std::fill(gradient, gradient + mlp_.num_parameters(), 0.0);
    *cost = DataLoss(mlp_, batch_, params, &scratch_, gradient);
    const std::vector<int>& w = mlp_.weight_indices();
    double sq = 0.0;
    for (int j : w) sq += params[j] * params[j];
    *cost += 0.5 * decay_ * sq / w.size();
    if (gradient) {
      for (int j : w) gradient[j] += decay_ * params[j] / w.size();
    }
    return std::isfinite(*cost);
  }
  int NumParameters() const override { return mlp_.num_parameters(); }

 private:
  const Mlp& mlp_;
  const Batch& batch_;
  double decay_;
  mutable Scratch scratch_;
};

class EarlyStopping : public ceres::IterationCallback {
 public:
  EarlyStopping(const Mlp& mlp, const Batch& test, const double* params, int patience, int interval,
                NnTrainReport* report)
      : mlp_(mlp),
        test_(test),
        params_(params),
        patience_(patience),
        interval_(interval),
        report_(report) {
    best_ = Eigen::Map<const Eigen::VectorXd>(params, mlp.num_parameters());
  }
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    report_->train_loss.push_back(summary.cost);
    if (test_.t.size() == 0) {
      best_ = Eigen::Map<const Eigen::VectorXd>(params_, mlp_.num_parameters());
      report_->best_iteration = summary.iteration;
      return ceres::SOLVER_CONTINUE;
    }
    if (summary.iteration % interval_ != 0) {
      report_->test_loss.push_back(std::numeric_limits<double>::quiet_NaN());
      return ceres::SOLVER_CONTINUE;
    }
    const double test_loss = DataLoss(mlp_, test_, params_, &scratch_, nullptr);
    report_->test_loss.push_back(test_loss);
    if (test_loss < best_loss_) {
      best_loss_ = test_loss;
      best_ = Eigen::Map<const Eigen::VectorXd>(params_, mlp_.num_parameters());
      report_->best_iteration = summary.iteration;
    } else if (patience_ > 0 && summary.iteration - report_->best_iteration >= patience_) {
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  const Eigen::VectorXd& best() const { return best_; }

 private:
  const Mlp& mlp_;
  const Batch& test_;
  const double* params_;
  int patience_, interval_;
  NnTrainReport* report_;
  Eigen::VectorXd best_;
  double best_loss_ = std::numeric_limits<double>::infinity();
  Scratch scratch_;
};

double Rmse(const ResidualNetwork& net, const ResidualDataset& data) {
  if (data.size() == 0) return 0.0;
  const Eigen::MatrixXd& target = net.kind() == TargetKind::kResidual ? data.residual : data.q;
  return std::sqrt((net.PredictBatch(data.inputs) - target).squaredNorm() / target.size());
}

}  // namespace

std::vector<int> SubsampleTrajectories(const ResidualDataset& data, int max_per_trajectory,
                                       unsigned seed) {
  if (max_per_trajectory < 0) {
    throw InvalidArgument("SubsampleTrajectories: max_per_trajectory must be >= 0");
  }
  if (static_cast<int>(data.trajectory.size()) != data.size()) {
    throw InvalidArgument("SubsampleTrajectories: " + std::to_string(data.trajectory.size()) +
                          " trajectory ids for " + std::to_string(data.size()) + " rows");
  }
  std::vector<int> rows;
  if (max_per_trajectory == 0) {
    rows.resize(data.size());
    for (int k = 0; k < data.size(); ++k) rows[k] = k;
    return rows;
  }
  std::map<int, std::vector<int>> by_trajectory;
  for (int k = 0; k < data.size(); ++k) by_trajectory[data.trajectory[k]].push_back(k);
  std::mt19937 rng(seed);
  const int K = max_per_trajectory;
  for (auto& [id, members] : by_trajectory) {
    const int m = static_cast<int>(members.size());
    if (m <= K) {
      rows.insert(rows.end(), members.begin(), members.end());
      continue;
    }
    std::stable_sort(members.begin(), members.end(),
                     [&](int a, int b) { return data.inputs(a, 0) < data.inputs(b, 0); });
    for (int j = 0; j < K; ++j) {
      const int begin = static_cast<int>(static_cast<long long>(j) * m / K);
      const int end = static_cast<int>(static_cast<long long>(j + 1) * m / K);
      rows.push_back(members[std::uniform_int_distribution<int>(begin, end - 1)(rng)]);
    }
  }
  std::sort(rows.begin(), rows.end());
  return rows;
}

double NetworkLoss(const ResidualNetwork& network, const ResidualDataset& data, double weight_decay,
                   const Eigen::VectorXd& parameters, Eigen::VectorXd* gradient) {
  const Batch batch = MakeBatch(network, data);
  const Objective objective(network.mlp(), batch, weight_decay);
  double cost = 0.0;
  if (gradient) gradient->resize(parameters.size());
  objective.Evaluate(parameters.data(), &cost, gradient ? gradient->data() : nullptr);
  return cost;
}

bool NnTrainOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(std::isfinite(weight_decay) && weight_decay >= 0.0)) {
    return fail("weight_decay = " + FormatExact(weight_decay) + " must be finite and >= 0");
  }
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (patience < 0) return fail("patience must be >= 0");
  if (test_interval < 1) return fail("test_interval must be >= 1");
  if (lbfgs_rank < 1) return fail("lbfgs_rank must be >= 1");
  if (max_samples_per_trajectory < 0) return fail("max_samples_per_trajectory must be >= 0");
  return true;
}

NnTrainReport TrainNetwork(ResidualNetwork* network, const ResidualDataset& train,
                           const ResidualDataset& test, const NnTrainOptions& options) {
  if (train.size() == 0) throw InvalidArgument("TrainNetwork: empty training set");
  if (train.nv != network->nv() || (test.size() > 0 && test.nv != network->nv())) {
    throw InvalidArgument("TrainNetwork: the data has " + std::to_string(train.nv) +
                          " joints, the network " + std::to_string(network->nv()));
  }
  auto check_data = [&](const ResidualDataset& d, const char* which) {
    const int n = network->nv();
    if (d.size() == 0) return;
    if (d.inputs.cols() != 2 * n + 2 || d.residual.rows() != d.inputs.rows() ||
        d.residual.cols() != n || d.q.rows() != d.inputs.rows() || d.q.cols() != n) {
      throw InvalidArgument(std::string("TrainNetwork: the ") + which +
                            " set's matrices do not have N x " + std::to_string(2 * n + 2) +
                            " inputs and N x " + std::to_string(n) + " targets");
    }
  };
  check_data(train, "training");
  check_data(test, "test");
  if (options.fine_tune && (network->parameters.size() != network->mlp().num_parameters() ||
                            network->input.shift.size() != 2 * network->nv() + 2 ||
                            network->input.scale.size() != 2 * network->nv() + 2 ||
                            network->output.shift.size() != network->nv() ||
                            network->output.scale.size() != network->nv())) {
    throw InvalidArgument(
        "TrainNetwork: fine-tuning needs parameters and normalisers of "
        "the network's sizes");
  }
  if (std::string why; !options.IsValid(&why)) throw InvalidArgument("TrainNetwork: " + why);
  const auto start = std::chrono::steady_clock::now();
  if (!options.fine_tune) {
    network->input = Normalizer::Fit(train.inputs, false);
    if (network->kind() == TargetKind::kResidual) {
      network->output = Normalizer::Fit(train.residual, true);
    } else {
      network->output = Normalizer::Fit(train.q, false);
    }
    network->parameters = network->mlp().InitialParameters(options.seed);
  }
  const Batch train_batch =
      options.max_samples_per_trajectory > 0
          ? MakeBatch(*network, train.Subset(SubsampleTrajectories(
                                    train, options.max_samples_per_trajectory, options.seed)))
          : MakeBatch(*network, train);
  const Batch test_batch =
      test.size() > 0 ? MakeBatch(*network, test) : Batch{Eigen::MatrixXd(), Eigen::MatrixXd(), {}};
  NnTrainReport report;
  report.train_samples = static_cast<int>(train_batch.x.cols());
  Eigen::VectorXd params = network->parameters;
  EarlyStopping stopping(network->mlp(), test_batch, params.data(), options.patience,
                         options.test_interval, &report);
  ceres::GradientProblem problem(new Objective(network->mlp(), train_batch, options.weight_decay));
  ceres::GradientProblemSolver::Options solver_options;
  solver_options.line_search_direction_type = ceres::LBFGS;
  solver_options.max_lbfgs_rank = options.lbfgs_rank;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = 1e-12;
  solver_options.gradient_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-14;
  solver_options.logging_type = ceres::SILENT;
  solver_options.update_state_every_iteration = true;
  solver_options.callbacks.push_back(&stopping);
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(solver_options, problem, params.data(), &summary);
  network->parameters = stopping.best();
  report.iterations = static_cast<int>(summary.iterations.size()) - 1;
  report.message = summary.message;
  report.train_rmse = Rmse(*network, train);
  report.test_rmse = Rmse(*network, test);
  report.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ecotraj::learning
