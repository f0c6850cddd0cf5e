// What the stages of `ecotraj reproduce` share (stages.h): the options and per-system settings,
// the output folders, the dataset config and the robot, filled in as the chain runs by the
// training stage (the split and the four models) and by ReadEvaluationTasks (the converged tasks
// of the three dataset folders); and the one way a result table is written and printed.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/common/paper_settings.h"
#include "ecotraj/experiments/common/report.h"
#include "ecotraj/experiments/reproduce/reproduce.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/residual_dataset.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::experiments::reproduce {

/// The shared per-system settings (experiments/common/paper_settings.h), the GP's L-BFGS
/// iterations, and the energy-trained NN ("nn-energy", beyond the paper): the data-trained
/// ensemble fine-tuned `energy_iterations` L-BFGS iterations with the trainer's energy term
/// (learning/nn_trainer.h) of weight `energy_weight` on `energy_intervals` Gauss intervals, over
/// at most `energy_tasks` training tasks and `energy_unlabelled` tasks between them per member.
struct Settings : PaperSettings {
  int gp_iterations = 100;
  int energy_iterations = 60;
  double energy_weight = 1.0;
  int energy_intervals = 8;
  int energy_tasks = 160;
  int energy_unlabelled = 0;
};

/// The system's settings, or the small ones of ReproduceOptions::quick: 3 members of 8,8,
/// 40 L-BFGS iterations, 20 inducing points, 5 GP samples, 10 GP iterations, 5 energy
/// iterations on 2 intervals.
Settings SettingsFor(const std::string& system, bool quick);

/// A converged task of a dataset folder with the oracle's and the cubic prior's energies (J).
struct EvaluationTask {
  ocp::Task task;
  double ocp_energy_j = 0.0, prior_energy_j = 0.0;
};

/// The converged tasks of a dataset folder, in the order of its meta.json.
std::vector<EvaluationTask> ReadEvaluationTasks(const std::string& dir);

/// The models of a system: residual and naive (the ablation's), NN ensemble and GP, and the
/// residual NN ensemble fine-tuned for the energy (nn_energy).
struct Models {
  learning::NnEnsemble nn, naive_nn, nn_energy;
  learning::GpRegressor gp, naive_gp;

  learning::NnEnsemble& Ensemble(learning::TargetKind target) {
    return target == learning::TargetKind::kNaive ? naive_nn : nn;
  }
  const learning::NnEnsemble& Ensemble(learning::TargetKind target) const {
    return target == learning::TargetKind::kNaive ? naive_nn : nn;
  }
  learning::GpRegressor& Gp(learning::TargetKind target) {
    return target == learning::TargetKind::kNaive ? naive_gp : gp;
  }
  const learning::GpRegressor& Gp(learning::TargetKind target) const {
    return target == learning::TargetKind::kNaive ? naive_gp : gp;
  }
};

struct Context {
  /// Creates OUT/SYSTEM/{results,models}/, reads CONFIG_DIR/SYSTEM.json and loads its robot
  /// (throwing as ocp::ReadDatasetConfig and dynamics::LoadRobot do).
  Context(const std::string& system_name, const ReproduceOptions& chain_options,
          std::ostream& table_stream, std::ostream& log_stream);
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  /// DIR for the grid ("grid": OUT/SYSTEM/dataset) or an evaluation set ("inside", "outside":
  /// OUT/SYSTEM/dataset/SET).
  std::string DatasetDir(const std::string& set) const;
  /// OUT/SYSTEM/models/NAME.json.
  std::string ModelPath(const std::string& name) const;

  /// Reads grid_tasks, inside_tasks and outside_tasks from the dataset folders.
  void ReadEvaluationTasks();

  /// Writes results/NAME.{csv,md} (a failure is a warning in the log) and prints the Markdown
  /// to `out`, with a blank line before and after.
  void PrintTable(const Table& table, const std::string& name) const;
  /// Logs a failed write or render as a warning.
  void Warn(const Status& status) const;

  // Fixed at construction.
  const std::string system;
  const ReproduceOptions options;
  std::ostream& out;  ///< the tables
  std::ostream& log;  ///< progress and warnings
  const Settings settings;
  const std::filesystem::path root;  ///< OUT/SYSTEM
  const std::string results_dir;     ///< OUT/SYSTEM/results
  ocp::DatasetConfig config;
  dynamics::Robot robot;

  // The training stage's: the 80/20 split by sample of the grid's rows, and the models.
  learning::ResidualDataset train_set, test_set;
  Models models;

  // ReadEvaluationTasks's.
  std::vector<EvaluationTask> grid_tasks, inside_tasks, outside_tasks;
};

}  // namespace ecotraj::experiments::reproduce
