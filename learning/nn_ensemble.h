// An ensemble of residual networks (the paper's NN ensemble): M members trained from different
// seeds on the same data; the mean is the point prediction, the standard deviation across members
// the epistemic uncertainty, and every member is a candidate for the planner.
//
// Model files (JSON, "format": "ecotraj-model", "version": 1): kind "nn-ensemble", target
// ("residual" or "naive"), robot name and joint count, hidden layer sizes, the input and output
// normalisers, every member's parameter vector, the hash of the training data, the training
// settings (weight decay, iterations, patience, seed, rows per trajectory, test interval; a file
// without the last two is read as 0, every row, and 1), and a checksum over all of it. Loading
// validates every field and the checksum, so a truncated or edited file is refused with a message
// naming the problem.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "ecotraj/learning/model_file_error.h"
#include "ecotraj/learning/nn_trainer.h"
#include "ecotraj/learning/residual_network.h"

namespace ecotraj::learning {

struct NnEnsemble {
  std::string robot;
  RobotFileHashes robot_files;  ///< of the training data's robot
  std::string data_hash;
  NnTrainOptions training;
  std::vector<ResidualNetwork> members;

  int nv() const { return members.empty() ? 0 : members.front().nv(); }
  /// Mean and standard deviation over the members of the prediction at one input.
  void Predict(double xi, const Eigen::VectorXd& q0, const Eigen::VectorXd& qf, double tf,
               Eigen::VectorXd* mean, Eigen::VectorXd* std_dev) const;
};

struct EnsembleTrainReport {
  std::vector<NnTrainReport> members;
  double time_s = 0.0;                       ///< wall time of the whole ensemble
  double train_rmse = 0.0, test_rmse = 0.0;  ///< of the ensemble mean
};

/// Trains `members` networks (seeds options.seed + k, which also draw each member's subsample of
/// the training rows when options.max_samples_per_trajectory > 0) in parallel on `threads`
/// threads. The result does not depend on `threads`. `progress`, when set, is called with
/// (members trained, members) as each member finishes (one call at a time). With
/// options.fine_tune the ensemble's own members (`members` of them, of `kind` and `hidden`, else
/// InvalidArgument) are the starting points, their normalisers kept.
EnsembleTrainReport TrainEnsemble(NnEnsemble* ensemble, TargetKind kind,
                                  const std::vector<int>& hidden, int members,
                                  const ResidualDataset& train, const ResidualDataset& test,
                                  const NnTrainOptions& options, int threads,
                                  const std::function<void(int done, int total)>& progress = {});

/// Writes atomically; throws std::runtime_error on failure.
void SaveEnsemble(const NnEnsemble& ensemble, const std::string& path);
/// Throws ModelFileError naming the file and the problem.
NnEnsemble LoadEnsemble(const std::string& path);

}  // namespace ecotraj::learning
