// Active learning (the paper's data-efficiency step): from a pool of candidate tasks, pick the k
// on which the planner is least certain, solve them with the oracle, add their samples to the
// training data, and update the regressor.
//
//   pick      every pool task is planned (planner/planner.h) and ranked by PlanResult::uncertainty,
//   the
//             RMS of the regressor's standard deviation over the score nodes and joints (rad);
//             the k largest are picked, most uncertain first (ties: the lower pool index first).
//             A task whose plan fails numerically ranks as uncertainty +inf.
//   solve     each picked task is solved by the oracle (ocp/min_energy_problem.h). A solve that
//             does not converge, fails, or (when verified) fails its re-simulation or ends
//             further than max_terminal_position_error from qf is not added; the report says why.
//   add       each added solution is sampled exactly as the dataset generator writes samples.csv
//             (SamplesOf, ocp/dataset/sampling.h): rows at sample_rate_hz from t = 0 to t = tf
//             inclusive, residual = q - prior, under a new trajectory id (one more than the
//             largest in train and test).
//             The new rows are split like the dataset (SplitBySample, test_fraction, split_seed;
//             the paper's 80/20 by default): the training share is appended to `train`, the rest
//             to `test`, so the enlarged data keeps a held-out share of the new tasks.
//   update    GP: a refit on the enlarged data (TrainGp with `refit`). With
//             GpTrainOptions::warm_start the kept model's normalisers and inducing inputs stay,
//             the hyperparameters start from the current ones, and `added_inducing` rows per
//             joint join the inducing inputs where the kernel is worst explained, so the new
//             tasks can lower the uncertainty; without it everything is fitted afresh (pass the
//             inducing count and seed the model was trained with so that only the data change),
//             and with far fewer inducing inputs than rows a new task may get none.
//             NN ensemble: every member is fine-tuned from its current weights with its
//             normalisers kept (NnTrainOptions::fine_tune). The paper fine-tunes for 200 epochs
//             of AdamW at learning rate 1e-4; the equivalent here is a short full-batch L-BFGS
//             run (default 200 iterations) with early stopping on the enlarged `test`: the
//             parameters kept are those with the lowest loss on it along the run. With
//             test_fraction = 0 the test set holds none of the new tasks, and early stopping keeps
//             the iterate that best preserves the old test error, often the starting one (no
//             update at all); an empty `test` keeps the last iterate instead.
//
// The hashes of train and test become HashBytes(old hash + the rows added to it, as text),
// and the model's data_hash is set to train's, so a model file saved afterwards names the data
// it was fitted on. The ensemble's `training` settings (its original training run) are left as they
// were.
#pragma once

#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/learning/residual_dataset.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::learning {

/// Fine-tuning defaults: from the current weights, 200 L-BFGS iterations.
inline NnTrainOptions DefaultFineTuneOptions() {
  NnTrainOptions o;
  o.fine_tune = true;
  o.max_iterations = 200;
  return o;
}

struct ActiveLearningOptions {
  int k = 4;                      ///< tasks added per call; 1 <= k <= pool size
  double sample_rate_hz = 100.0;  ///< rate of the added samples (the dataset's); > 0
  double test_fraction = 0.2;     ///< share of the new rows held out in `test`; in [0, 1)
  unsigned split_seed = 1;        ///< seeds that split
  /// A solution whose verified terminal position error exceeds this (rad) is not added (the
  /// dataset generator's default, ocp::DatasetConfig::max_terminal_position_error).
  double max_terminal_position_error = 1e-4;
  PlannerOptions planner;     ///< how the uncertainty is computed (the GP samples do not enter it)
  ocp::OracleOptions oracle;  ///< solving the picked tasks
  /// NN: used as given, with fine_tune required to be true. Its weight decay is the
  /// NnTrainOptions default; set it to the ensemble's (NnEnsemble::training.weight_decay) to
  /// fine-tune on the objective the ensemble was trained on.
  NnTrainOptions fine_tune = DefaultFineTuneOptions();
  GpTrainOptions refit;  ///< GP: the refit's settings
  int threads = 1;       ///< oracle solves and ensemble members in parallel; >= 1

  /// Checks k >= 1, the rate, the threshold, threads and the nested options (not k against a
  /// pool). On failure returns false and writes the problem.
  bool IsValid(std::string* error) const;
};

struct ActiveLearningReport {
  std::vector<int> picked;                 ///< pool indices, most uncertain first
  std::vector<double> uncertainty_before;  ///< planner uncertainty of every pool task (rad)
  std::vector<double> uncertainty_after;   ///< the same after the update
  /// Per picked task (same order): the oracle's solution, and the trajectory id its rows got
  /// in `train` (-1 when it was not added).
  std::vector<ocp::OracleSolution> solutions;
  std::vector<int> trajectory_ids;
  int tasks_added = 0;
  int samples_added = 0;       ///< rows appended to `train`
  int test_samples_added = 0;  ///< rows appended to `test` (the held-out share)
  /// The update's training reports (NN: one per member; GP: the refit). Empty / default when
  /// nothing was added (the model is then left unchanged).
  std::vector<NnTrainReport> fine_tune;
  GpTrainReport refit;
  double time_s = 0.0;  ///< wall time of the whole call
  std::string message;  ///< why a picked task was not added, one line each; empty if none
};

/// One active-learning step for an NN ensemble (see the file comment). `train` and `test` are
/// enlarged in place and `model` updated; `test` is the early-stopping set of the fine-tuning.
/// Input errors are found before anything is changed. Throws
/// InvalidArgument for invalid options, k > pool size, a pool task that fails
/// ocp::CheckTask (the message names the task index), a model the planner refuses (another
/// robot or joint count), or data of another joint count.
ActiveLearningReport ActiveLearn(const dynamics::Robot& robot, const std::vector<ocp::Task>& pool,
                                 const ActiveLearningOptions& options, NnEnsemble* model,
                                 ResidualDataset* train, ResidualDataset* test);

/// The same for a GP regressor: the update is a refit on the enlarged `train` (`test` only
/// enters the refit's reported test error).
ActiveLearningReport ActiveLearn(const dynamics::Robot& robot, const std::vector<ocp::Task>& pool,
                                 const ActiveLearningOptions& options, GpRegressor* model,
                                 ResidualDataset* train, ResidualDataset* test);

/// The dataset rows of one solution, exactly those ocp::GenerateDataset writes for it
/// (ocp::SampleTrajectory, ocp/dataset/sampling.h): samples at
/// t_j = j / rate_hz for j < ceil(tf rate_hz) and the last at t = tf (xi = 1 exactly), each with
/// input (xi, q0, qf, tf), residual r and q = prior + r, all under `trajectory_id`. For the
/// oracle's ocp::ResidualSplineTrajectory r is its spline residual, exactly 0 at xi = 0 and 1;
/// for any other trajectory r = q(t) - prior(t). The metadata (nv, system, robot) is copied from
/// `like`; `hash` is HashBytes of ocp::HashText of the rows. Throws InvalidArgument for
/// rate_hz <= 0, or a task or trajectory whose joint count differs from `like`'s (when
/// like.nv > 0) or from each other, or whose tf differ.
ResidualDataset SamplesOf(const ocp::Task& task, const ocp::Trajectory& optimum, double rate_hz,
                          int trajectory_id, const ResidualDataset& like);

}  // namespace ecotraj::learning
