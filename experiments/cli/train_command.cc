// ecotraj train: fit a residual regressor (learning/) to a dataset (ocp/dataset/ files).
#include <CLI/CLI.hpp>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <thread>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/cli/commands.h"
#include "ecotraj/experiments/cli/parse.h"
#include "ecotraj/experiments/common/paper_settings.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"

namespace ecotraj::cli {
namespace {

// Sizes accepted on the command line: those a model file may declare (model_file_error.h; far
// beyond the paper's 10 x 100-100 networks and 100 inducing points).
using learning::kMaxHiddenLayers;
using learning::kMaxHiddenUnits;
using learning::kMaxInducing;
using learning::kMaxMembers;

// A fit whose error is not finite (e.g. data with huge values) is refused before anything is
// written.
void RefuseNonFinite(double train_rmse, double test_rmse) {
  if (!std::isfinite(train_rmse) || !std::isfinite(test_rmse)) {
    throw InputError("training gave a non-finite fit (RMSE train " + FormatExact(train_rmse) +
                     ", test " + FormatExact(test_rmse) +
                     "): the data may hold huge or non-finite values; no model was written");
  }
}

class TrainCommand : public Command {
 public:
  explicit TrainCommand(CLI::App& root)
      : Command(root, "train", "Train a residual regressor on a dataset") {
    app_->add_option("--robot", robot_, "robot name the dataset was made for")->required();
    app_->add_option("--data", data_, "dataset directory (samples.csv + meta.json)")->required();
    app_->add_option("--model", model_, "nn | naive-nn | gp | naive-gp")->required();
    app_->add_option("--inducing", gp_options_.inducing, "GP inducing points")
        ->capture_default_str();
    app_->add_option("--gp-rows", gp_options_.hyperparameter_rows,
                     "GP: training rows the hyperparameters are fitted on (seeded subset; 0: all)")
        ->capture_default_str();
    app_->add_option("--out", out_, "model file to write")->required();
    members_opt_ =
        app_->add_option("--members", members_, "ensemble size (default: the paper's per system)");
    hidden_opt_ = app_->add_option("--hidden", hidden_,
                                   "hidden layer sizes, e.g. 50,50 (default: per system)");
    weight_decay_opt_ =
        app_->add_option("--weight-decay", weight_decay_, "weight decay (default: per system)");
    max_iterations_opt_ = app_->add_option("--max-iterations", max_iterations_,
                                           "L-BFGS iterations per member (default: per system)");
    patience_opt_ = app_->add_option("--patience", patience_,
                                     "early-stopping patience, 0: off (default: per system)");
    samples_opt_ = app_->add_option(
        "--max-samples-per-trajectory", samples_per_trajectory_,
        "training rows per trajectory in each member's data term, drawn per member "
        "(0: all; default: per system)");
    test_interval_opt_ = app_->add_option(
        "--test-interval", test_interval_,
        "iterations between early-stopping evaluations of the test loss (default: per system)");
    app_->add_option("--split", split_, "sample (the paper's 80/20) | trajectory")
        ->capture_default_str();
    app_->add_option("--seed", options_.seed, "seed of the split and the first member")
        ->capture_default_str();
    app_->add_option("--threads", threads_, "members trained in parallel")->capture_default_str();
    app_->add_option(
            "--energy-weight", options_.energy_weight,
            "NN: weight of the energy term, the planner's score of each member's own plan on the "
            "training tasks (0: the paper's data-only training)")
        ->capture_default_str();
    app_->add_option("--energy-intervals", options_.energy_intervals,
                     "NN: Gauss intervals (8 nodes each) of the energy term's rule")
        ->capture_default_str();
    app_->add_option("--energy-tasks", options_.energy_tasks,
                     "NN: the energy term over at most this many training tasks per member, drawn "
                     "with the member's seed (0: all)")
        ->capture_default_str();
    app_->add_option("--energy-unlabelled", options_.energy_unlabelled_tasks,
                     "NN: tasks between the training tasks (no OCP solve) the energy term also "
                     "runs over, per member")
        ->capture_default_str();
    app_->add_option("--init", init_,
                     "NN: fine-tune this ensemble (its members, sizes and normalisers) instead of "
                     "starting from random weights");
    app_->add_option("--curves", curves_,
                     "write the loss curves as CSV (member,iteration,train_loss,test_loss)");
  }

  int Run(std::ostream& out, std::ostream& err) const override {
    if (model_ != "nn" && model_ != "naive-nn" && model_ != "gp" && model_ != "naive-gp") {
      throw InputError("--model '" + model_ + "' is not one of nn, naive-nn, gp, naive-gp");
    }
    const bool gp = model_ == "gp" || model_ == "naive-gp";
    const learning::TargetKind kind = (model_ == "nn" || model_ == "gp")
                                          ? learning::TargetKind::kResidual
                                          : learning::TargetKind::kNaive;
    // Every option is checked, and the output is known to be writable, before any work.
    auto given = [](const CLI::Option* o) { return o->count() > 0; };
    if (given(members_opt_) && (members_ < 1 || members_ > kMaxMembers)) {
      throw InputError("--members = " + std::to_string(members_) + " must be in [1, " +
                       std::to_string(kMaxMembers) + "]");
    }
    if (given(weight_decay_opt_) && !(std::isfinite(weight_decay_) && weight_decay_ >= 0.0)) {
      throw InputError("--weight-decay must be finite and >= 0");
    }
    if (given(max_iterations_opt_) && max_iterations_ < 1) {
      throw InputError("--max-iterations must be >= 1");
    }
    if (given(patience_opt_) && patience_ < 0) throw InputError("--patience must be >= 0");
    if (given(samples_opt_) && samples_per_trajectory_ < 0) {
      throw InputError("--max-samples-per-trajectory must be >= 0");
    }
    if (given(test_interval_opt_) && test_interval_ < 1) {
      throw InputError("--test-interval must be >= 1");
    }
    if (given(hidden_opt_) && hidden_.empty()) throw InputError("--hidden is empty");
    if (threads_ < 1) throw InputError("--threads must be >= 1");
    if (gp_options_.hyperparameter_rows < 0) throw InputError("--gp-rows must be >= 0");
    if (gp_options_.inducing < 1 || gp_options_.inducing > kMaxInducing) {
      throw InputError("--inducing must be in [1, " + std::to_string(kMaxInducing) + "]");
    }
    if (!(std::isfinite(options_.energy_weight) && options_.energy_weight >= 0.0)) {
      throw InputError("--energy-weight must be finite and >= 0");
    }
    if (options_.energy_intervals < 1) throw InputError("--energy-intervals must be >= 1");
    if (options_.energy_tasks < 0) throw InputError("--energy-tasks must be >= 0");
    if (options_.energy_unlabelled_tasks < 0) {
      throw InputError("--energy-unlabelled must be >= 0");
    }
    if (gp && (options_.energy_weight > 0.0 || !init_.empty())) {
      throw InputError("--energy-weight and --init are for NN models (--model nn)");
    }
    if (options_.energy_weight > 0.0 && kind != learning::TargetKind::kResidual) {
      throw InputError(
          "--energy-weight is for the residual model (--model nn); the naive one "
          "is the ablation, trained on its data alone");
    }
    if (split_ != "sample" && split_ != "trajectory") {
      throw InputError("--split '" + split_ + "' is not sample or trajectory");
    }
    CheckWritable(out_);
    if (!curves_.empty()) CheckWritable(curves_);

    const learning::ResidualDataset data = learning::LoadResidualDataset(data_);
    if (data.robot != robot_) {
      throw InputError("the dataset in '" + data_ + "' is for the " + data.robot + ", not the " +
                       robot_);
    }
    experiments::PaperSettings d = experiments::PaperSettingsFor(data.system);
    if (!hidden_.empty()) {
      d.hidden.clear();
      const Eigen::VectorXd h = ParseVector(hidden_, "--hidden");
      if (h.size() > kMaxHiddenLayers) {
        throw InputError("--hidden has " + std::to_string(h.size()) + " layers, at most " +
                         std::to_string(kMaxHiddenLayers) + " are accepted");
      }
      for (int k = 0; k < h.size(); ++k) {
        if (!(h(k) >= 1 && h(k) <= kMaxHiddenUnits) || h(k) != std::floor(h(k))) {
          throw InputError("--hidden sizes must be integers in [1, " +
                           std::to_string(kMaxHiddenUnits) + "]");
        }
        d.hidden.push_back(static_cast<int>(h(k)));
      }
    }
    learning::NnEnsemble ensemble;
    if (!init_.empty()) {
      ensemble = learning::LoadEnsemble(init_);
      const learning::ResidualNetwork& first = ensemble.members.front();
      if (first.kind() != kind || first.nv() != data.nv) {
        throw InputError("--init '" + init_ + "' holds a " +
                         learning::TargetKindName(first.kind()) + " model of " +
                         std::to_string(first.nv()) + " joints, not a " +
                         learning::TargetKindName(kind) + " model of " + std::to_string(data.nv));
      }
      const std::vector<int>& sizes = first.mlp().sizes();
      const std::vector<int> hidden(sizes.begin() + 1, sizes.end() - 1);
      const int count = static_cast<int>(ensemble.members.size());
      if ((given(hidden_opt_) && d.hidden != hidden) ||
          (given(members_opt_) && members_ != count)) {
        throw InputError("--init '" + init_ + "' has " + std::to_string(count) +
                         " members of other sizes than --members / --hidden ask for");
      }
      d.hidden = hidden;
      d.members = count;
    }
    if (given(members_opt_)) d.members = members_;
    if (given(weight_decay_opt_)) d.weight_decay = weight_decay_;
    if (given(max_iterations_opt_)) d.max_iterations = max_iterations_;
    if (given(patience_opt_)) d.patience = patience_;
    if (given(samples_opt_)) d.samples_per_trajectory = samples_per_trajectory_;
    if (given(test_interval_opt_)) d.test_interval = test_interval_;
    learning::NnTrainOptions options = options_;
    options.weight_decay = d.weight_decay;
    options.max_iterations = d.max_iterations;
    options.patience = d.patience;
    options.max_samples_per_trajectory = d.samples_per_trajectory;
    options.test_interval = d.test_interval;
    options.fine_tune = !init_.empty();
    dynamics::Robot robot;
    if (options.energy_weight > 0.0) {
      robot = dynamics::LoadRobot(robot_);
      if (robot.model.nv() != data.nv) {
        throw InputError("--robot '" + robot_ + "' has " + std::to_string(robot.model.nv()) +
                         " joints, the dataset " + std::to_string(data.nv));
      }
      options.energy_model = &robot.model;
    }
    const learning::Split split =
        split_ == "sample" ? learning::SplitBySample(data.size(), 0.2, options.seed)
                           : learning::SplitByTrajectory(data.trajectory, 0.2, options.seed);
    const learning::ResidualDataset train = data.Subset(split.train),
                                    test = data.Subset(split.test);
    const Eigen::MatrixXd& target =
        kind == learning::TargetKind::kResidual ? data.residual : data.q;
    const double spread =
        std::sqrt((target.rowwise() - target.colwise().mean()).squaredNorm() / target.size());
    if (gp) {
      learning::GpRegressor regressor;
      learning::GpTrainOptions gp_options = gp_options_;
      gp_options.seed = options.seed;
      experiments::Progress progress(err, data.system + " " + model_, "joints");
      gp_options.progress = [&progress](int done, int total) { progress(done, total); };
      gp_options.max_iterations =
          std::min(given(max_iterations_opt_) ? max_iterations_ : 2000, 1000);
      const learning::GpTrainReport report =
          learning::TrainGp(&regressor, kind, train, test, gp_options);
      RefuseNonFinite(report.train_rmse, report.test_rmse);
      learning::SaveGp(regressor, out_);
      out << std::setprecision(4) << data.system << " " << model_ << ": one sparse GP per joint, "
          << std::min<int>(gp_options.inducing, train.size()) << " inducing points, "
          << train.size() << " train / " << test.size() << " test samples (" << split_
          << " split)\n  mean RMSE: train " << report.train_rmse << " rad, test "
          << report.test_rmse << " rad (" << 100.0 * report.test_rmse / spread
          << " % of the target's spread " << spread << " rad)\n";
      for (size_t i = 0; i < report.joints.size(); ++i) {
        const learning::GpFitReport& j = report.joints[i];
        out << std::defaultfloat << std::setprecision(6) << "  joint " << i + 1 << ": "
            << j.iterations << " L-BFGS iterations on " << j.fit_rows << " rows, bound "
            << j.initial_bound << " -> " << j.final_bound << ", " << std::fixed
            << std::setprecision(1) << j.time_s << " s (" << j.message << ")\n";
      }
      out << "  training time " << std::fixed << std::setprecision(1) << report.time_s
          << " s; model written to " << out_ << "\n";
      return 0;
    }
    experiments::Progress progress(err, data.system + " " + model_, "members");
    const learning::EnsembleTrainReport report = learning::TrainEnsemble(
        &ensemble, kind, d.hidden, d.members, train, test, options, threads_,
        [&progress](int done, int total) { progress(done, total); });
    RefuseNonFinite(report.train_rmse, report.test_rmse);
    learning::SaveEnsemble(ensemble, out_);
    if (!curves_.empty()) {
      std::ostringstream csv;
      csv.precision(17);
      csv << "member,iteration,train_loss,test_loss\n";
      for (size_t m = 0; m < report.members.size(); ++m) {
        const learning::NnTrainReport& r = report.members[m];
        for (size_t k = 0; k < r.train_loss.size(); ++k) {
          csv << m << "," << k << "," << r.train_loss[k] << ","
              << (k < r.test_loss.size() ? r.test_loss[k] : 0.0) << "\n";
        }
      }
      WriteFileAtomically(curves_, csv.str());
    }
    out << std::setprecision(4) << data.system << " " << model_ << ": " << d.members
        << " members, hidden";
    for (int h : d.hidden) out << " " << h;
    out << ", weight decay " << d.weight_decay << ", " << train.size() << " train / " << test.size()
        << " test samples (" << split_
        << " split)\n  data term: " << report.members.front().train_samples << " rows per member ("
        << (d.samples_per_trajectory > 0
                ? "at most " + std::to_string(d.samples_per_trajectory) + " per trajectory"
                : std::string("all"))
        << "); iterations per member:";
    for (const learning::NnTrainReport& r : report.members) out << " " << r.iterations;
    out << " (at most " << d.max_iterations << ", patience " << d.patience << ", test loss every "
        << d.test_interval << ")\n"
        << (options.energy_weight > 0.0
                ? "  energy term (weight " + FormatExact(options.energy_weight) + ", " +
                      std::to_string(options.energy_intervals) +
                      " intervals): each member's own plan reaches, of the OCP's saving,"
                : std::string());
    for (const learning::NnTrainReport& r : report.members) {
      if (options.energy_weight > 0.0) {
        out << " " << std::setprecision(4) << r.train_share << " (test " << r.test_share << ")";
      }
    }
    out << (options.energy_weight > 0.0 ? "\n" : "") << "  ensemble-mean RMSE: train "
        << report.train_rmse << " rad, test " << report.test_rmse << " rad ("
        << 100.0 * report.test_rmse / spread << " % of the target's spread " << spread
        << " rad)\n  training time " << std::fixed << std::setprecision(1) << report.time_s
        << " s on " << threads_ << " threads; model written to " << out_ << "\n";
    return 0;
  }

 private:
  std::string robot_, data_, model_, out_, hidden_, curves_, init_, split_ = "sample";
  int members_ = 0, max_iterations_ = 0, patience_ = 0, samples_per_trajectory_ = 0,
      test_interval_ = 0;
  double weight_decay_ = 0.0;
  CLI::Option *members_opt_ = nullptr, *hidden_opt_ = nullptr, *weight_decay_opt_ = nullptr,
              *max_iterations_opt_ = nullptr, *patience_opt_ = nullptr, *samples_opt_ = nullptr,
              *test_interval_opt_ = nullptr;
  learning::NnTrainOptions options_;
  learning::GpTrainOptions gp_options_;
  int threads_ = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
};

}  // namespace

std::unique_ptr<Command> AddTrainCommand(CLI::App& root) {
  return std::make_unique<TrainCommand>(root);
}

}  // namespace ecotraj::cli
