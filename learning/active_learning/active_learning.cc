#include "ecotraj/learning/active_learning/active_learning.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/base/hash.h"
#include "ecotraj/dynamics/base/parallel_for.h"
#include "ecotraj/ocp/dataset/samples_file.h"
#include "ecotraj/ocp/dataset/sampling.h"

namespace ecotraj::learning {
namespace {

// The rows as text (what the data hash covers, ocp::HashText).
std::string RowsText(const ResidualDataset& d) { return ocp::HashText(ToSampleRows(d)); }

void Append(ResidualDataset* to, const ResidualDataset& rows) {
  const int old = to->size(), add = rows.size();
  auto grow = [&](Eigen::MatrixXd* m, const Eigen::MatrixXd& extra) {
    Eigen::MatrixXd joined(old + add, extra.cols());
    if (old > 0) joined.topRows(old) = *m;
    joined.bottomRows(add) = extra;
    *m = std::move(joined);
  };
  grow(&to->inputs, rows.inputs);
  grow(&to->residual, rows.residual);
  grow(&to->q, rows.q);
  to->trajectory.insert(to->trajectory.end(), rows.trajectory.begin(), rows.trajectory.end());
}

// Planner uncertainty of every pool task (+inf for a numerical failure).
std::vector<double> Uncertainties(const Planner& planner, const std::vector<ocp::Task>& pool) {
  PlannerWorkspace ws(planner);
  std::vector<double> u(pool.size());
  for (size_t j = 0; j < pool.size(); ++j) {
    const PlanStatus status = planner.Plan(pool[j], &ws);
    if (status == PlanStatus::kOk) {
      u[j] = ws.result.uncertainty;
    } else if (status == PlanStatus::kNumericalFailure) {
      u[j] = std::numeric_limits<double>::infinity();
    } else {
      throw InvalidArgument("ActiveLearn: pool task " + std::to_string(j) +
                            " cannot be planned: " + planner.DescribeInvalidTask(pool[j]));
    }
  }
  return u;
}

// The planner of `model` for the uncertainties; `what` names the model in the error.
template <typename Model>
Planner UncertaintyPlanner(const dynamics::Robot& robot, const Model& model,
                           const PlannerOptions& options, const char* what) {
  try {
    return Planner(robot.model, model, options);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string("ActiveLearn: the planner refuses the ") + what + ": " +
                          e.what());
  }
}

// Why a solution is not added; empty when it is.
std::string Rejection(const ocp::OracleSolution& s, double max_terminal_position_error) {
  if (!s.converged()) return std::string("oracle ") + ocp::ToString(s.status) + ": " + s.message;
  if (!s.trajectory) return "oracle returned no trajectory";
  if (s.verified && !s.verification.integrated) {
    return "verification failed: " + s.verification.message;
  }
  if (s.verified && !(s.verification.terminal_position_error <= max_terminal_position_error)) {
    return "verification terminal position error " +
           FormatExact(s.verification.terminal_position_error) + " rad > " +
           FormatExact(max_terminal_position_error);
  }
  return "";
}

// The shared steps; `update(train)` updates the model on the enlarged data.
template <typename Model, typename Update>
ActiveLearningReport ActiveLearnImpl(const dynamics::Robot& robot,
                                     const std::vector<ocp::Task>& pool,
                                     const ActiveLearningOptions& options, Model* model,
                                     ResidualDataset* train, ResidualDataset* test,
                                     Update&& update) {
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw InvalidArgument("ActiveLearn: " + why);
  if (model == nullptr || train == nullptr || test == nullptr) {
    throw InvalidArgument("ActiveLearn: model, train and test must not be null");
  }
  if (options.k > static_cast<int>(pool.size())) {
    throw InvalidArgument("ActiveLearn: k = " + std::to_string(options.k) +
                          " exceeds the pool size " + std::to_string(pool.size()));
  }
  for (size_t j = 0; j < pool.size(); ++j) {
    if (!ocp::CheckTask(robot.model, pool[j], &why)) {
      throw InvalidArgument("ActiveLearn: pool task " + std::to_string(j) + ": " + why);
    }
  }
  const int n = robot.model.nv();
  for (const ResidualDataset* d : {train, test}) {
    if (d->size() > 0 && d->nv != n) {
      throw InvalidArgument("ActiveLearn: the data has " + std::to_string(d->nv) + " joints, the " +
                            robot.name + " has " + std::to_string(n));
    }
  }

  ActiveLearningReport report;
  report.uncertainty_before =
      Uncertainties(UncertaintyPlanner(robot, *model, options.planner, "model"), pool);
  std::vector<int> order(pool.size());
  std::iota(order.begin(), order.end(), 0);
  const std::vector<double>& u = report.uncertainty_before;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return u[a] > u[b]; });
  report.picked.assign(order.begin(), order.begin() + options.k);

  // Solve the picked tasks.
  const ocp::MinEnergyOracle oracle(robot, options.oracle);
  report.solutions.resize(options.k);
  ParallelFor(options.k, options.threads, [&](int i) {
    try {
      report.solutions[i] = oracle.Solve(pool[report.picked[i]]);
    } catch (const std::exception& e) {
      report.solutions[i].status = ocp::SolveStatus::kFailed;
      report.solutions[i].message = std::string("refused: ") + e.what();
    }
  });

  // Their samples under new trajectory ids.
  int next_id = 0;
  for (const std::vector<int>* ids : {&train->trajectory, &test->trajectory}) {
    for (int id : *ids) next_id = std::max(next_id, id + 1);
  }
  ResidualDataset added;
  for (int i = 0; i < options.k; ++i) {
    const ocp::OracleSolution& s = report.solutions[i];
    const std::string rejection = Rejection(s, options.max_terminal_position_error);
    if (!rejection.empty()) {
      report.trajectory_ids.push_back(-1);
      report.message +=
          "pool task " + std::to_string(report.picked[i]) + " not added: " + rejection + "\n";
      continue;
    }
    const ResidualDataset rows =
        SamplesOf(pool[report.picked[i]], *s.trajectory, options.sample_rate_hz, next_id, *train);
    report.trajectory_ids.push_back(next_id++);
    ++report.tasks_added;
    if (added.size() == 0) {
      added = rows;
    } else {
      Append(&added, rows);
    }
  }

  // Split like the dataset, append, and update the model.
  if (report.tasks_added > 0) {
    const Split split = SplitBySample(added.size(), options.test_fraction, options.split_seed);
    for (auto [to, rows] : {std::pair{train, &split.train}, std::pair{test, &split.test}}) {
      if (rows->empty()) continue;
      const ResidualDataset share = added.Subset(*rows);
      if (to->size() == 0) {
        to->nv = share.nv;
        to->system = share.system;
        to->robot = share.robot;
        to->robot_files = share.robot_files;
      }
      Append(to, share);
      to->hash = HashBytes(to->hash + "\n" + RowsText(share));
    }
    report.samples_added = static_cast<int>(split.train.size());
    report.test_samples_added = static_cast<int>(split.test.size());
    update(&report);
    model->data_hash = train->hash;
  }
  report.uncertainty_after =
      Uncertainties(UncertaintyPlanner(robot, *model, options.planner, "updated model"), pool);
  report.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace

bool ActiveLearningOptions::IsValid(std::string* error) const {
  std::ostringstream os;
  std::string why;
  if (k < 1) {
    os << "k = " << k << " must be >= 1";
  } else if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz)) {
    os << "sample_rate_hz = " << sample_rate_hz << " must be finite and > 0";
  } else if (!(test_fraction >= 0.0 && test_fraction < 1.0)) {
    os << "test_fraction = " << test_fraction << " must be in [0, 1)";
  } else if (!(max_terminal_position_error > 0.0)) {
    os << "max_terminal_position_error = " << max_terminal_position_error << " must be > 0";
  } else if (threads < 1) {
    os << "threads = " << threads << " must be >= 1";
  } else if (!planner.IsValid(&why)) {
    os << "planner options: " << why;
  } else if (!oracle.IsValid(&why)) {
    os << "oracle options: " << why;
  } else if (!fine_tune.fine_tune) {
    os << "fine_tune.fine_tune must be true (members are fine-tuned from their weights)";
  } else if (fine_tune.max_iterations < 1 || fine_tune.patience < 0 ||
             !(fine_tune.weight_decay >= 0.0) || fine_tune.lbfgs_rank < 1) {
    os << "fine_tune options: max_iterations, lbfgs_rank >= 1, patience, weight_decay >= 0";
  } else if (refit.inducing < 1 || refit.max_iterations < 0) {
    os << "refit options: inducing >= 1, max_iterations >= 0";
  } else {
    return true;
  }
  if (error) *error = os.str();
  return false;
}

ActiveLearningReport ActiveLearn(const dynamics::Robot& robot, const std::vector<ocp::Task>& pool,
                                 const ActiveLearningOptions& options, NnEnsemble* model,
                                 ResidualDataset* train, ResidualDataset* test) {
  return ActiveLearnImpl(
      robot, pool, options, model, train, test, [&](ActiveLearningReport* report) {
        report->fine_tune.resize(model->members.size());
        ParallelFor(static_cast<int>(model->members.size()), options.threads, [&](int m) {
          report->fine_tune[m] = TrainNetwork(&model->members[m], *train, *test, options.fine_tune);
        });
      });
}

ActiveLearningReport ActiveLearn(const dynamics::Robot& robot, const std::vector<ocp::Task>& pool,
                                 const ActiveLearningOptions& options, GpRegressor* model,
                                 ResidualDataset* train, ResidualDataset* test) {
  return ActiveLearnImpl(
      robot, pool, options, model, train, test, [&](ActiveLearningReport* report) {
        report->refit = TrainGp(model, model->kind, *train, *test, options.refit);
      });
}

ResidualDataset SamplesOf(const ocp::Task& task, const ocp::Trajectory& optimum, double rate_hz,
                          int trajectory_id, const ResidualDataset& like) {
  const int n = static_cast<int>(task.q0.size());
  if (like.nv > 0 && like.nv != n) {
    throw InvalidArgument("SamplesOf: the task has " + std::to_string(n) + " joints, the data " +
                          std::to_string(like.nv));
  }
  ocp::SampleRows rows;
  try {
    rows = ocp::SampleTrajectory(task, optimum, rate_hz, trajectory_id);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string("SamplesOf: ") + e.what());
  }
  ResidualDataset d = ToResidualDataset(rows);
  d.system = like.system;
  d.robot = like.robot;
  d.robot_files = like.robot_files;
  d.hash = HashBytes(ocp::HashText(rows));
  return d;
}

}  // namespace ecotraj::learning
