#include "ecotraj/learning/nn_ensemble.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/base/parallel_for.h"
#include "ecotraj/learning/model_file.h"

namespace ecotraj::learning {
namespace {

using Json = model_file::Json;
using model_file::FromNormalizer;
using model_file::FromVector;
using model_file::ToInteger;
using model_file::ToNormalizer;
using model_file::ToNv;
using model_file::ToTargetKind;
using model_file::ToVector;

Json Payload(const NnEnsemble& e) {
  Json j;
  const ResidualNetwork& first = e.members.front();
  j["kind"] = "nn-ensemble";
  j["target"] = TargetKindName(first.kind());
  j["robot"] = e.robot;
  if (e.robot_files.known()) j["robot_files"] = model_file::FromRobotFiles(e.robot_files);
  j["nv"] = first.nv();
  std::vector<int> hidden(first.mlp().sizes().begin() + 1, first.mlp().sizes().end() - 1);
  j["hidden"] = hidden;
  j["input_normalizer"] = FromNormalizer(first.input);
  j["output_normalizer"] = FromNormalizer(first.output);
  j["data_hash"] = e.data_hash;
  j["training"] = {{"optimizer", "ceres L-BFGS (GradientProblemSolver), full batch"},
                   {"weight_decay", e.training.weight_decay},
                   {"max_iterations", e.training.max_iterations},
                   {"patience", e.training.patience},
                   {"seed", e.training.seed},
                   {"max_samples_per_trajectory", e.training.max_samples_per_trajectory},
                   {"test_interval", e.training.test_interval},
                   {"energy_weight", e.training.energy_weight},
                   {"energy_intervals", e.training.energy_intervals},
                   {"energy_tasks", e.training.energy_tasks},
                   {"energy_unlabelled_tasks", e.training.energy_unlabelled_tasks}};
  Json members = Json::array();
  for (const ResidualNetwork& m : e.members) members.push_back(FromVector(m.parameters));
  j["members"] = members;
  return j;
}

}  // namespace

void NnEnsemble::Predict(double xi, const Eigen::VectorXd& q0, const Eigen::VectorXd& qf, double tf,
                         Eigen::VectorXd* mean, Eigen::VectorXd* std_dev) const {
  const int n = nv();
  Eigen::MatrixXd all(n, members.size());
  Eigen::VectorXd y(n), dy(n), ddy(n);
  for (size_t k = 0; k < members.size(); ++k) {
    members[k].Predict(xi, q0, qf, tf, y, dy, ddy);
    all.col(k) = y;
  }
  *mean = all.rowwise().mean();
  *std_dev = ((all.colwise() - *mean).array().square().rowwise().sum() /
              std::max<double>(1.0, members.size() - 1.0))
                 .sqrt()
                 .matrix();
}

EnsembleTrainReport TrainEnsemble(NnEnsemble* ensemble, TargetKind kind,
                                  const std::vector<int>& hidden, int members,
                                  const ResidualDataset& train, const ResidualDataset& test,
                                  const NnTrainOptions& options, int threads,
                                  const std::function<void(int done, int total)>& progress) {
  if (members < 1 || threads < 1) throw InvalidArgument("TrainEnsemble: members, threads >= 1");
  const auto start = std::chrono::steady_clock::now();
  ensemble->robot = train.robot;
  ensemble->robot_files = train.robot_files;
  ensemble->data_hash = train.hash;
  ensemble->training = options;
  ensemble->training.energy_model = nullptr;  // not the ensemble's to keep
  if (options.fine_tune) {
    const std::vector<int> sizes = ResidualNetwork(kind, train.nv, hidden).mlp().sizes();
    bool same = static_cast<int>(ensemble->members.size()) == members;
    for (const ResidualNetwork& m : ensemble->members) {
      same = same && m.kind() == kind && m.mlp().sizes() == sizes;
    }
    if (!same) {
      throw InvalidArgument("TrainEnsemble: fine-tuning needs the ensemble's " +
                            std::to_string(members) + " members of the given kind and sizes");
    }
  } else {
    ensemble->members.assign(members, ResidualNetwork(kind, train.nv, hidden));
  }
  EnsembleTrainReport report;
  report.members.resize(members);
  std::mutex progress_mutex;
  int trained = 0;
  ParallelFor(members, threads, [&](int k) {
    NnTrainOptions o = options;
    o.seed = options.seed + k;
    report.members[k] = TrainNetwork(&ensemble->members[k], train, test, o);
    if (progress) {
      const std::lock_guard<std::mutex> lock(progress_mutex);
      progress(++trained, members);
    }
  });
  auto rmse = [&](const ResidualDataset& d) {
    if (d.size() == 0) return 0.0;
    Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(d.size(), d.nv);
    for (const ResidualNetwork& m : ensemble->members) mean += m.PredictBatch(d.inputs);
    mean /= members;
    const Eigen::MatrixXd& target = kind == TargetKind::kResidual ? d.residual : d.q;
    return std::sqrt((mean - target).squaredNorm() / target.size());
  };
  report.train_rmse = rmse(train);
  report.test_rmse = rmse(test);
  report.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

void SaveEnsemble(const NnEnsemble& ensemble, const std::string& path) {
  if (ensemble.members.empty()) throw std::runtime_error("SaveEnsemble: no member");
  model_file::Write(path, Payload(ensemble), 1);
}

NnEnsemble LoadEnsemble(const std::string& path) {
  const Json m = model_file::Read(path, "nn-ensemble");
  return model_file::NamingFile(model_file::Where(path), [&] {
    const TargetKind kind = ToTargetKind(m.at("target"));
    const int nv = ToNv(m.at("nv"));
    // Every size is bounded, and the members' parameter counts checked against the
    // architecture, before a network is allocated.
    constexpr long long kIntMax = std::numeric_limits<int>::max();
    const Json& hidden_json = m.at("hidden");
    if (!hidden_json.is_array() || hidden_json.size() > static_cast<size_t>(kMaxHiddenLayers)) {
      throw ModelFileError("hidden must be an array of at most " +
                           std::to_string(kMaxHiddenLayers) + " layer sizes");
    }
    std::vector<int> hidden;
    for (const Json& h : hidden_json) {
      hidden.push_back(static_cast<int>(ToInteger(h, 1, kMaxHiddenUnits, "hidden layer size")));
    }
    const Json& members = m.at("members");
    if (!members.is_array() || members.empty()) throw ModelFileError("no member");
    if (members.size() > static_cast<size_t>(kMaxMembers)) {
      throw ModelFileError("members has " + std::to_string(members.size()) + " entries, at most " +
                           std::to_string(kMaxMembers) + " are accepted");
    }
    long long parameters = 0;
    int inputs = 2 * nv + 2;
    hidden.push_back(nv);
    for (int outputs : hidden) {
      parameters += (inputs + 1LL) * outputs;
      inputs = outputs;
    }
    hidden.pop_back();
    for (size_t k = 0; k < members.size(); ++k) {
      if (!members[k].is_array() || static_cast<long long>(members[k].size()) != parameters) {
        throw ModelFileError("member " + std::to_string(k) + " parameters must have " +
                             std::to_string(parameters) + " numbers (the architecture's)");
      }
    }
    NnEnsemble e;
    e.robot = m.at("robot");
    e.robot_files = model_file::ToRobotFiles(m);
    e.data_hash = m.at("data_hash");
    const Json& training = m.at("training");
    e.training.weight_decay = training.at("weight_decay");
    e.training.max_iterations =
        static_cast<int>(ToInteger(training.at("max_iterations"), 0, kIntMax, "max_iterations"));
    e.training.patience =
        static_cast<int>(ToInteger(training.at("patience"), 0, kIntMax, "patience"));
    e.training.seed = static_cast<unsigned>(
        ToInteger(training.at("seed"), 0, std::numeric_limits<unsigned>::max(), "seed"));
    // Absent from files written before they existed: every row was used, every iteration tested.
    e.training.max_samples_per_trajectory =
        static_cast<int>(ToInteger(training.value("max_samples_per_trajectory", Json(0)), 0,
                                   kIntMax, "training.max_samples_per_trajectory"));
    e.training.test_interval = static_cast<int>(
        ToInteger(training.value("test_interval", Json(1)), 1, kIntMax, "training.test_interval"));
    // Absent from files written before the energy term existed: trained on the data alone.
    const Json& energy_weight = training.value("energy_weight", Json(0.0));
    if (!energy_weight.is_number() || !std::isfinite(energy_weight.get<double>()) ||
        energy_weight.get<double>() < 0.0) {
      throw ModelFileError("training.energy_weight must be a finite number >= 0");
    }
    e.training.energy_weight = energy_weight.get<double>();
    e.training.energy_intervals = static_cast<int>(
        ToInteger(training.value("energy_intervals", Json(NnTrainOptions{}.energy_intervals)), 1,
                  kIntMax, "training.energy_intervals"));
    e.training.energy_tasks = static_cast<int>(
        ToInteger(training.value("energy_tasks", Json(0)), 0, kIntMax, "training.energy_tasks"));
    e.training.energy_unlabelled_tasks =
        static_cast<int>(ToInteger(training.value("energy_unlabelled_tasks", Json(0)), 0, kIntMax,
                                   "training.energy_unlabelled_tasks"));
    ResidualNetwork proto(kind, nv, hidden);
    const int d = 2 * nv + 2;
    proto.input = ToNormalizer(m.at("input_normalizer"), d, "input");
    proto.output = ToNormalizer(m.at("output_normalizer"), nv, "output");
    if ((proto.input.scale.array() <= 0).any() || (proto.output.scale.array() <= 0).any()) {
      throw ModelFileError("normaliser scales must be > 0");
    }
    for (size_t k = 0; k < members.size(); ++k) {
      ResidualNetwork net = proto;
      net.parameters = ToVector(members[k], proto.mlp().num_parameters(),
                                "member " + std::to_string(k) + " parameters");
      e.members.push_back(net);
    }
    return e;
  });
}

}  // namespace ecotraj::learning
