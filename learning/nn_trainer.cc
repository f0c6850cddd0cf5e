#include "ecotraj/learning/nn_trainer.h"

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>
#include <ceres/iteration_callback.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <stdexcept>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/model.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/rnea_derivatives.h"
#include "ecotraj/ocp/energy.h"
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

// The energy term over the tasks of a set's trajectories (nn_trainer.h): the joule and friction
// parts of the energy of prior + residual at the Gauss nodes, with their exact gradient.
class EnergyTerm {
 public:
  struct Scratch {
    explicit Scratch(const dynamics::Model& model) : data(model) {}
    Mlp::AlongInputTape tape;
    Eigen::MatrixXd x, dl;
    dynamics::Data data;
    Eigen::VectorXd q, v, a, ru, gq, gv, ga;
  };

  // Over the tasks of `data`'s trajectories; with max_tasks > 0 over at most that many of them,
  // drawn with `seed` (std::mt19937 shuffle of the ids in increasing order, the first kept);
  // with `unlabelled` > 0 also over that many tasks between them (drawn after the shuffle from
  // the same generator: two of data's tasks a, b and lambda in [0, 1), the task
  // lambda a + (1 - lambda) b in q0, qf and tf), which need no OCP solve: their energies enter the
  // sum, the savings' sum is scaled by (labelled + unlabelled) / labelled.
  EnergyTerm(const ResidualNetwork& net, const ResidualDataset& data, const NnTrainOptions& o,
             int max_tasks = 0, unsigned seed = 0, int unlabelled = 0)
      : net_(net), model_(*o.energy_model), mu_(o.energy_weight) {
    const int n = net.nv(), nodes = ocp::kEnergyGaussPoints * o.energy_intervals;
    xi_.resize(nodes);
    w_.resize(nodes);
    ocp::EnergyQuadrature(0.0, 1.0, o.energy_intervals, xi_, w_);
    std::map<int, int> first_row;
    for (int r = 0; r < data.size(); ++r) first_row.emplace(data.trajectory[r], r);
    std::vector<int> all_rows;
    for (const auto& [id, r] : first_row) all_rows.push_back(r);
    std::mt19937 rng(seed);
    if (max_tasks > 0 && static_cast<int>(first_row.size()) > max_tasks) {
      std::vector<int> ids;
      for (const auto& [id, r] : first_row) ids.push_back(id);
      std::shuffle(ids.begin(), ids.end(), rng);
      ids.resize(max_tasks);
      std::map<int, int> kept;
      for (int id : ids) kept.emplace(id, first_row.at(id));
      first_row = std::move(kept);
    }
    Scratch s(model_);
    for (const auto& [id, r] : first_row) {
      const auto saving = data.saving_j.find(id);
      if (saving == data.saving_j.end()) {
        throw InvalidArgument(
            "TrainNetwork: the energy term needs the OCP's saving of trajectory " +
            std::to_string(id) + " (meta.json's energies)");
      }
      Task t;
      t.q0 = data.inputs.row(r).segment(1, n).transpose();
      t.qf = data.inputs.row(r).segment(1 + n, n).transpose();
      t.tf = data.inputs(r, 2 * n + 1);
      t.x = ((data.inputs.row(r).transpose() - net.input.shift).array() / net.input.scale.array())
                .matrix();
      saving_ += saving->second;
      t.prior = Energy(t, nullptr, &s, nullptr);
      prior_ += t.prior;
      tasks_.push_back(std::move(t));
    }
    if (!(saving_ > 0.0)) {
      throw InvalidArgument("TrainNetwork: the OCP's savings over the energy term's " +
                            std::to_string(tasks_.size()) + " tasks sum to " +
                            FormatExact(saving_) + " J; the term needs a positive sum");
    }
    const int labelled = static_cast<int>(tasks_.size());
    std::uniform_int_distribution<int> pick(0, static_cast<int>(all_rows.size()) - 1);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int k = 0; k < unlabelled; ++k) {
      const int a = all_rows[pick(rng)], b = all_rows[pick(rng)];
      const double lambda = unit(rng);
      Task t;
      const Eigen::VectorXd in =
          (lambda * data.inputs.row(a) + (1.0 - lambda) * data.inputs.row(b)).transpose();
      t.q0 = in.segment(1, n);
      t.qf = in.segment(1 + n, n);
      t.tf = in(2 * n + 1);
      t.x = ((in - net.input.shift).array() / net.input.scale.array()).matrix();
      t.prior = Energy(t, nullptr, &s, nullptr);
      prior_ += t.prior;
      tasks_.push_back(std::move(t));
    }
    saving_ *= static_cast<double>(tasks_.size()) / labelled;
  }

  bool empty() const { return tasks_.empty(); }

  /// mu (1 + (sum E_k - sum P_k) / sum S_k); gradient (nullable) accumulates its gradient.
  double Evaluate(const double* params, Scratch* s, double* gradient) const {
    if (tasks_.empty()) return 0.0;
    return mu_ * (1.0 - Share(params, s, gradient));
  }

  /// sum (P_k - E_k) / sum S_k; gradient (nullable) accumulates Evaluate's gradient.
  double Share(const double* params, Scratch* s, double* gradient) const {
    double energy = 0.0;
    for (const Task& t : tasks_) energy += Energy(t, params, s, gradient);
    return (prior_ - energy) / saving_;
  }

 private:
  struct Task {
    Eigen::VectorXd q0, qf;
    double tf = 0.0;
    Eigen::VectorXd x;  // normalised inputs (xi's entry replaced per node)
    double prior = 0.0;
  };

  // The task's energy (joule and friction parts) with the network's residual (params; nullptr:
  // the prior alone); gradient (nullable) accumulates mu / sum S_k times its gradient.
  double Energy(const Task& t, const double* params, Scratch* s, double* gradient) const {
    const int n = net_.nv(), nodes = static_cast<int>(xi_.size());
    const Mlp& mlp = net_.mlp();
    const double tf = t.tf, gain = 1.0 / net_.input.scale(0);
    const Eigen::VectorXd& sigma = net_.output.scale;
    const Eigen::VectorXd dq = t.qf - t.q0;
    const Eigen::Map<const Eigen::VectorXd> p(params, params ? mlp.num_parameters() : 0);
    if (params != nullptr) {
      s->x = t.x.replicate(1, nodes);
      for (int g = 0; g < nodes; ++g) s->x(0, g) = (xi_(g) - net_.input.shift(0)) * gain;
      mlp.ForwardAlongInputTaped(p, s->x, 0, gain, &s->tape);
      if (gradient != nullptr) s->dl.resize(n, 3 * nodes);
    }
    const double seed = mu_ / saving_;
    double energy = 0.0;
    for (int g = 0; g < nodes; ++g) {
      const ocp::Derivatives2 h = ocp::CubicBlend(xi_(g)), m = ocp::BoundaryScaling(xi_(g));
      s->q = t.q0 + h.value * dq;
      s->v = (h.d1 / tf) * dq;
      s->a = (h.d2 / (tf * tf)) * dq;
      if (params != nullptr) {
        const Eigen::MatrixXd& out = s->tape.a.back();
        const auto o = out.col(g), o1 = out.col(nodes + g), o2 = out.col(2 * nodes + g);
        s->q += sigma.cwiseProduct(m.value * o);
        s->v += sigma.cwiseProduct(m.d1 * o + m.value * o1) / tf;
        s->a += sigma.cwiseProduct(m.d2 * o + 2.0 * m.d1 * o1 + m.value * o2) / (tf * tf);
      }
      const double w = w_(g) * tf;
      if (gradient == nullptr) {
        const Eigen::VectorXd& u = dynamics::Rnea(model_, s->data, s->q, s->v, s->a);
        double power = s->v.dot(s->data.tau_friction);
        for (int i = 0; i < n; ++i) power += model_.actuators[i].r * u(i) * u(i);
        energy += w * power;
        continue;
      }
      dynamics::ComputeRneaDerivatives(model_, s->data, s->q, s->v, s->a);
      const Eigen::VectorXd& u = s->data.tau;
      double power = s->v.dot(s->data.tau_friction);
      s->ru.resize(n);
      s->gv.resize(n);
      for (int i = 0; i < n; ++i) {
        const dynamics::Actuator& act = model_.actuators[i];
        power += act.r * u(i) * u(i);
        s->ru(i) = 2.0 * w * act.r * u(i);
        s->gv(i) = w * (s->data.tau_friction(i) + s->v(i) * act.FrictionTorqueDerivative(s->v(i)));
      }
      energy += w * power;
      // dE/dq, dE/dv, dE/da at the node, then through q = p + r, v = (p' + r') / tf,
      // a = (p'' + r'') / tf^2 and r = s sigma o, r' = s' sigma o + s sigma o', ...
      s->gq.noalias() = s->data.dtau_dq.transpose() * s->ru;
      s->gv.noalias() += s->data.dtau_dv.transpose() * s->ru;
      s->ga.noalias() = s->data.M * s->ru;
      s->gv /= tf;
      s->ga /= tf * tf;
      s->dl.col(g) = seed * sigma.cwiseProduct(m.value * s->gq + m.d1 * s->gv + m.d2 * s->ga);
      s->dl.col(nodes + g) = seed * sigma.cwiseProduct(m.value * s->gv + 2.0 * m.d1 * s->ga);
      s->dl.col(2 * nodes + g) = seed * sigma.cwiseProduct(m.value * s->ga);
    }
    if (gradient != nullptr && params != nullptr) {
      mlp.BackwardAlongInput(p, s->dl, &s->tape,
                             Eigen::Map<Eigen::VectorXd>(gradient, mlp.num_parameters()));
    }
    return energy;
  }

  const ResidualNetwork& net_;
  const dynamics::Model& model_;
  double mu_;
  Eigen::VectorXd xi_, w_;
  std::vector<Task> tasks_;
  double prior_ = 0.0, saving_ = 0.0;
};

class Objective : public ceres::FirstOrderFunction {
 public:
  Objective(const Mlp& mlp, const Batch& batch, double weight_decay,
            const EnergyTerm* energy = nullptr, const dynamics::Model* model = nullptr)
      : mlp_(mlp), batch_(batch), decay_(weight_decay), energy_(energy) {
    if (energy_ != nullptr) energy_scratch_.emplace(*model);
  }
  bool Evaluate(const double* params, double* cost, double* gradient) const override {
    if (gradient) std::fill(gradient, gradient + mlp_.num_parameters(), 0.0);
    *cost = DataLoss(mlp_, batch_, params, &scratch_, gradient);
    if (energy_ != nullptr) *cost += energy_->Evaluate(params, &*energy_scratch_, gradient);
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
  const EnergyTerm* energy_;
  mutable Scratch scratch_;
  mutable std::optional<EnergyTerm::Scratch> energy_scratch_;
};

class EarlyStopping : public ceres::IterationCallback {
 public:
  EarlyStopping(const Mlp& mlp, const Batch& test, const EnergyTerm* test_energy,
                const dynamics::Model* model, const double* params, int patience, int interval,
                NnTrainReport* report)
      : mlp_(mlp),
        test_(test),
        energy_(test_energy),
        params_(params),
        patience_(patience),
        interval_(interval),
        report_(report) {
    best_ = Eigen::Map<const Eigen::VectorXd>(params, mlp.num_parameters());
    if (energy_ != nullptr) energy_scratch_.emplace(*model);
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
    double test_loss = DataLoss(mlp_, test_, params_, &scratch_, nullptr);
    if (energy_ != nullptr) test_loss += energy_->Evaluate(params_, &*energy_scratch_, nullptr);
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
  const EnergyTerm* energy_;
  const double* params_;
  int patience_, interval_;
  NnTrainReport* report_;
  Eigen::VectorXd best_;
  double best_loss_ = std::numeric_limits<double>::infinity();
  Scratch scratch_;
  std::optional<EnergyTerm::Scratch> energy_scratch_;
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

namespace {

// The energy term's preconditions beyond NnTrainOptions::IsValid.
void CheckEnergyTerm(const ResidualNetwork& network, const NnTrainOptions& options,
                     const char* caller) {
  if (std::string why; !options.IsValid(&why))
    throw InvalidArgument(std::string(caller) + ": " + why);
  if (options.energy_weight > 0.0 && network.kind() != TargetKind::kResidual) {
    throw InvalidArgument(std::string(caller) +
                          ": the energy term is for residual models (the naive model is the "
                          "ablation, trained on its data alone)");
  }
  if (options.energy_model != nullptr && options.energy_model->nv() != network.nv()) {
    throw InvalidArgument(std::string(caller) + ": energy_model has " +
                          std::to_string(options.energy_model->nv()) + " joints, the network " +
                          std::to_string(network.nv()));
  }
}

}  // namespace

double NetworkObjective(const ResidualNetwork& network, const ResidualDataset& data,
                        const NnTrainOptions& options, const Eigen::VectorXd& parameters,
                        Eigen::VectorXd* gradient) {
  CheckEnergyTerm(network, options, "NetworkObjective");
  const Batch batch = MakeBatch(network, data);
  std::optional<EnergyTerm> energy;
  if (options.energy_weight > 0.0) {
    energy.emplace(network, data, options, options.energy_tasks, options.seed,
                   options.energy_unlabelled_tasks);
  }
  const Objective objective(network.mlp(), batch, options.weight_decay, energy ? &*energy : nullptr,
                            options.energy_model);
  double cost = 0.0;
  if (gradient) gradient->resize(parameters.size());
  objective.Evaluate(parameters.data(), &cost, gradient ? gradient->data() : nullptr);
  return cost;
}

double NetworkEnergyShare(const ResidualNetwork& network, const ResidualDataset& data,
                          const NnTrainOptions& options) {
  NnTrainOptions o = options;
  o.energy_weight = 1.0;
  if (o.energy_model == nullptr) {
    throw InvalidArgument("NetworkEnergyShare: no energy_model (the robot's dynamics)");
  }
  CheckEnergyTerm(network, o, "NetworkEnergyShare");
  const EnergyTerm term(network, data, o);
  EnergyTerm::Scratch scratch(*o.energy_model);
  return term.Share(network.parameters.data(), &scratch, nullptr);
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
  if (!(std::isfinite(energy_weight) && energy_weight >= 0.0)) {
    return fail("energy_weight = " + FormatExact(energy_weight) + " must be finite and >= 0");
  }
  if (energy_intervals < 1) return fail("energy_intervals must be >= 1");
  if (energy_tasks < 0) return fail("energy_tasks must be >= 0");
  if (energy_unlabelled_tasks < 0) return fail("energy_unlabelled_tasks must be >= 0");
  if (energy_weight > 0.0 && energy_model == nullptr) {
    return fail("energy_weight > 0 needs energy_model (the robot's dynamics)");
  }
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
  CheckEnergyTerm(*network, options, "TrainNetwork");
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
  std::optional<EnergyTerm> train_energy, test_energy;
  if (options.energy_weight > 0.0) {
    train_energy.emplace(*network, train, options, options.energy_tasks, options.seed,
                         options.energy_unlabelled_tasks);
    if (test.size() > 0) test_energy.emplace(*network, test, options);
  }
  NnTrainReport report;
  report.train_samples = static_cast<int>(train_batch.x.cols());
  Eigen::VectorXd params = network->parameters;
  EarlyStopping stopping(network->mlp(), test_batch, test_energy ? &*test_energy : nullptr,
                         options.energy_model, params.data(), options.patience,
                         options.test_interval, &report);
  ceres::GradientProblem problem(new Objective(network->mlp(), train_batch, options.weight_decay,
                                               train_energy ? &*train_energy : nullptr,
                                               options.energy_model));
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
  report.train_share = report.test_share = std::numeric_limits<double>::quiet_NaN();
  if (train_energy) {
    EnergyTerm::Scratch scratch(*options.energy_model);
    report.train_share = (options.energy_tasks > 0 || options.energy_unlabelled_tasks > 0
                              ? EnergyTerm(*network, train, options)
                              : *train_energy)
                             .Share(network->parameters.data(), &scratch, nullptr);
    if (test_energy) {
      report.test_share = test_energy->Share(network->parameters.data(), &scratch, nullptr);
    }
  }
  report.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ecotraj::learning
