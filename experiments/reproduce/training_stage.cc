#include <Eigen/Core>
#include <cmath>
#include <exception>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <string>

#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/residual_dataset.h"

namespace ecotraj::experiments::reproduce {
namespace {

// Train time and RMSEs (rad) of a model trained now.
struct TrainingResult {
  double time_s = 0, train_rmse = 0, test_rmse = 0;
};

// Whether PATH holds a model of this kind trained on `data` (for an ensemble: with the
// configured member count; for the energy-trained one also with the configured energy term and
// iterations); if so it is loaded into context->models.
bool ReuseModel(Context* context, const std::string& path, bool is_nn, learning::TargetKind target,
                const learning::ResidualDataset& data, bool energy = false) {
  if (!std::filesystem::exists(path)) return false;
  try {
    const Settings& s = context->settings;
    if (is_nn) {
      learning::NnEnsemble e = learning::LoadEnsemble(path);
      bool reused = e.data_hash == data.hash && static_cast<int>(e.members.size()) == s.members;
      if (energy) {
        reused = reused && e.training.energy_weight == s.energy_weight &&
                 e.training.energy_intervals == s.energy_intervals &&
                 e.training.energy_tasks == s.energy_tasks &&
                 e.training.energy_unlabelled_tasks == s.energy_unlabelled &&
                 e.training.max_iterations == s.energy_iterations;
        if (reused) context->models.nn_energy = e;
      } else {
        reused = reused && e.training.energy_weight == 0.0;
        if (reused) context->models.Ensemble(target) = e;
      }
      return reused;
    }
    learning::GpRegressor g = learning::LoadGp(path);
    const bool reused = g.data_hash == data.hash;
    if (reused) context->models.Gp(target) = g;
    return reused;
  } catch (const std::exception& e) {
    context->log << "  " << path << " not reused: " << e.what() << "\n";
    return false;
  }
}

TrainingResult TrainAndSaveEnsemble(Context* context, const std::string& name,
                                    learning::TargetKind target, const std::string& path) {
  const Settings& s = context->settings;
  learning::NnTrainOptions options;
  options.weight_decay = s.weight_decay;
  options.max_iterations = s.max_iterations;
  options.patience = s.patience;
  options.max_samples_per_trajectory = s.samples_per_trajectory;
  options.test_interval = s.test_interval;
  learning::NnEnsemble& e = context->models.Ensemble(target);
  Progress progress(context->log, "  " + context->system + " training " + name, "members");
  const learning::EnsembleTrainReport r = learning::TrainEnsemble(
      &e, target, s.hidden, s.members, context->train_set, context->test_set, options,
      context->options.threads, [&progress](int done, int total) { progress(done, total); });
  learning::SaveEnsemble(e, path);
  return {r.time_s, r.train_rmse, r.test_rmse};
}

// The data-trained residual ensemble (context->models.nn) fine-tuned with the energy term.
TrainingResult TrainAndSaveEnergyEnsemble(Context* context, const std::string& path) {
  const Settings& s = context->settings;
  learning::NnTrainOptions options;
  options.weight_decay = s.weight_decay;
  options.max_iterations = s.energy_iterations;
  options.patience = 0;
  options.max_samples_per_trajectory = s.samples_per_trajectory;
  options.test_interval = s.test_interval;
  options.fine_tune = true;
  options.energy_weight = s.energy_weight;
  options.energy_intervals = s.energy_intervals;
  options.energy_tasks = s.energy_tasks;
  options.energy_unlabelled_tasks = s.energy_unlabelled;
  options.energy_model = &context->robot.model;
  learning::NnEnsemble& e = context->models.nn_energy;
  e = context->models.nn;
  Progress progress(context->log, "  " + context->system + " training nn-energy", "members");
  const learning::EnsembleTrainReport r = learning::TrainEnsemble(
      &e, learning::TargetKind::kResidual, s.hidden, s.members, context->train_set,
      context->test_set, options, context->options.threads,
      [&progress](int done, int total) { progress(done, total); });
  learning::SaveEnsemble(e, path);
  return {r.time_s, r.train_rmse, r.test_rmse};
}

TrainingResult TrainAndSaveGp(Context* context, const std::string& name,
                              learning::TargetKind target, const std::string& path) {
  learning::GpTrainOptions options;
  options.inducing = context->settings.inducing;
  options.max_iterations = context->settings.gp_iterations;
  Progress progress(context->log, "  " + context->system + " training " + name, "joints");
  options.progress = [&progress](int done, int total) { progress(done, total); };
  learning::GpRegressor& g = context->models.Gp(target);
  const learning::GpTrainReport r =
      learning::TrainGp(&g, target, context->train_set, context->test_set, options);
  learning::SaveGp(g, path);
  return {r.time_s, r.train_rmse, r.test_rmse};
}

}  // namespace

void TrainingStage(Context* context) {
  const learning::ResidualDataset data = learning::LoadResidualDataset(context->DatasetDir("grid"));
  const learning::Split split = learning::SplitBySample(data.size(), 0.2, 1);
  context->train_set = data.Subset(split.train);
  context->test_set = data.Subset(split.test);
  Table table({"model",
               "members_or_inducing",
               {"train_time_s", "%.1f"},
               {"train_rmse_rad", "%.3g"},
               {"test_rmse_rad", "%.3g"},
               {"test_rmse_share_%", "%.3g"},
               "reused"},
              context->system + ": regressors (80/20 split by sample)");
  bool nn_reused = false;
  for (const std::string name : {"nn", "nn-energy", "naive-nn", "gp", "naive-gp"}) {
    const bool naive = name.rfind("naive", 0) == 0, energy = name == "nn-energy";
    const learning::TargetKind target =
        naive ? learning::TargetKind::kNaive : learning::TargetKind::kResidual;
    const bool is_nn = name.find("nn") != std::string::npos;
    const std::string path = context->ModelPath(name);
    // The RMSE of predicting the target's mean, against which the test RMSE is shown.
    const Eigen::MatrixXd& values = naive ? data.q : data.residual;
    const double spread =
        std::sqrt((values.rowwise() - values.colwise().mean()).squaredNorm() / values.size());
    // The energy-trained ensemble is fine-tuned from the data-trained one: retrained with it.
    const bool reused =
        (!energy || nn_reused) && ReuseModel(context, path, is_nn, target, data, energy);
    if (name == "nn") nn_reused = reused;
    TrainingResult result;
    if (!reused) {
      context->log << "  " << context->system << ": training " << name << "...\n" << std::flush;
      result = energy  ? TrainAndSaveEnergyEnsemble(context, path)
               : is_nn ? TrainAndSaveEnsemble(context, name, target, path)
                       : TrainAndSaveGp(context, name, target, path);
      context->log << "  " << context->system << ": " << name << " trained in " << std::fixed
                   << std::setprecision(1) << result.time_s << " s, test RMSE "
                   << std::setprecision(6) << result.test_rmse << " rad\n";
    }
    const auto trained = [&](double v) { return reused ? Cell() : Cell(v); };
    table.AddRow({name, is_nn ? context->settings.members : context->settings.inducing,
                  trained(result.time_s), trained(result.train_rmse), trained(result.test_rmse),
                  trained(100.0 * result.test_rmse / spread), reused ? "yes" : "no"});
  }
  context->PrintTable(table, "training");
}

}  // namespace ecotraj::experiments::reproduce
