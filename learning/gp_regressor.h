// The GP regressor of the residual (or, for the ablation, of q): one sparse GP (svgp.h) per
// joint on normalised targets, sharing M inducing inputs drawn (seeded) from the training rows
// (a warm-start refit may append inducing inputs per joint, see GpTrainOptions).
// The residual regressor uses the boundary kernel, so its mean, standard deviation and samples
// vanish at xi = 0 and 1; the naive one uses the plain RBF kernel on q with a mean offset.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "ecotraj/learning/model_file_error.h"
#include "ecotraj/learning/residual_dataset.h"
#include "ecotraj/learning/residual_network.h"
#include "ecotraj/learning/svgp.h"

namespace ecotraj::learning {

struct GpRegressor {
  TargetKind kind = TargetKind::kResidual;
  std::string robot, data_hash;
  RobotFileHashes robot_files;  ///< of the training data's robot
  Normalizer input, output;
  std::vector<Svgp> joints;

  int nv() const { return static_cast<int>(joints.size()); }
  /// Posterior mean and standard deviation of the prediction (r or q) at one input.
  void Predict(double xi, const Eigen::VectorXd& q0, const Eigen::VectorXd& qf, double tf,
               Eigen::VectorXd* mean, Eigen::VectorXd* std_dev) const;
};

struct GpTrainOptions {
  int inducing = 100;        ///< the paper's 100 inducing points
  unsigned seed = 1;         ///< draws the inducing points and the hyperparameter rows
  int max_iterations = 100;  ///< L-BFGS iterations per joint
  /// Training rows the hyperparameters are fitted on (GpFitOptions::hyperparameter_rows): a
  /// seeded random subset of this many rows, 0 for all. q(u) always uses all training rows.
  int hyperparameter_rows = 5000;
  /// Initial noise variances sn^2 on the normalised targets (sf^2 starts at 256 for the boundary
  /// kernel, 1 for the plain one; lengthscales at 1): the fit runs from each and keeps the one
  /// of highest bound on all rows (the bound is multimodal; a start much below 1e-2 makes the
  /// initial bound so poor, ~ -1e3 N, that L-BFGS's first steps can leave the good basin).
  /// Ignored on a warm start. Not empty.
  std::vector<double> initial_noise_variances = {1e-1, 1e-2};
  /// When set, called with (joints fitted, joints) after each joint's fit (progress reports).
  std::function<void(int done, int total)> progress;
  /// Refit an already trained `gp` on (typically enlarged) data instead of starting afresh: its
  /// kind, input and output normalisers and inducing inputs are kept, the hyperparameter fit
  /// starts from its current hyperparameters (a few iterations usually suffice), and q(u) is
  /// recomputed on all of `train`. New data inform the posterior only through the inducing
  /// inputs: data far from all of them reduce no variance unless `added_inducing` > 0.
  bool warm_start = false;
  /// On a warm start, per joint, up to this many training rows are appended to the kept
  /// inducing inputs (fewer when those already explain every row), chosen greedily where the
  /// current kernel is worst explained by the inducing inputs (largest k(x, x) - k_xm Kmm^-1 k_mx,
  /// a pivoted Cholesky of Knn); the joints' inducing inputs may then differ. 0 keeps them
  /// unchanged.
  int added_inducing = 0;

  /// False (with a message naming the field) unless inducing >= 1, max_iterations,
  /// hyperparameter_rows and added_inducing >= 0, and initial_noise_variances is non-empty with
  /// finite positive entries.
  bool IsValid(std::string* error) const;
};

struct GpTrainReport {
  /// Per joint, the report of the kept start; its time_s covers all starts.
  std::vector<GpFitReport> joints;
  double train_rmse = 0.0, test_rmse = 0.0, time_s = 0.0;
};

/// Fits `gp` to `train` (one sparse GP per joint) and reports the mean's RMSE on `train` and
/// `test` (0 for an empty set). Throws InvalidArgument for an empty training set, invalid
/// options, or a warm start whose `gp` is not a trained regressor of this kind and joint count.
GpTrainReport TrainGp(GpRegressor* gp, TargetKind kind, const ResidualDataset& train,
                      const ResidualDataset& test, const GpTrainOptions& options);

/// Model files ("format": "ecotraj-model", kind "svgp"): kind, target, robot, normalisers, per
/// joint the hyperparameters, inducing inputs, alpha and the two factored matrices, the data
/// hash, and a checksum. Writes atomically.
void SaveGp(const GpRegressor& gp, const std::string& path);
/// Throws ModelFileError naming the file and the problem.
GpRegressor LoadGp(const std::string& path);

}  // namespace ecotraj::learning
