// The GP regressor of the residual (or, for the ablation, of q): one sparse GP (svgp.h) per
// joint on normalised targets, sharing M inducing inputs drawn (seeded) from the training rows.
// The residual regressor uses the boundary kernel, so its mean, standard deviation and samples
// vanish at xi = 0 and 1; the naive one uses the plain RBF kernel on q with a mean offset.
#pragma once

#include <string>
#include <vector>

#include "learning/model_file_error.h"
#include "learning/residual_dataset.h"
#include "learning/residual_network.h"
#include "learning/svgp.h"

namespace ecotraj::learning {

struct GpRegressor {
  TargetKind kind = TargetKind::kResidual;
  std::string robot, data_hash;
  Normalizer input, output;
  std::vector<Svgp> joints;

  int nv() const { return static_cast<int>(joints.size()); }
  /// Posterior mean and standard deviation of the prediction (r or q) at one input.
  void Predict(double xi, const Eigen::VectorXd& q0, const Eigen::VectorXd& qf, double tf,
               Eigen::VectorXd* mean, Eigen::VectorXd* std_dev) const;
};

struct GpTrainOptions {
  int inducing = 100;  ///< the paper's 100 inducing points
  unsigned seed = 1;   ///< draws the inducing points
  int max_iterations = 100;
};

struct GpTrainReport {
  std::vector<GpFitReport> joints;
  double train_rmse = 0.0, test_rmse = 0.0, time_s = 0.0;
};

GpTrainReport TrainGp(GpRegressor* gp, TargetKind kind, const ResidualDataset& train,
                      const ResidualDataset& test, const GpTrainOptions& options);

/// Model files ("format": "ecotraj-model", kind "svgp"): kind, target, robot, normalisers, per
/// joint the hyperparameters, inducing inputs, alpha and the two factored matrices, the data
/// hash, and a checksum. Writes atomically.
void SaveGp(const GpRegressor& gp, const std::string& path);
/// Throws ModelFileError naming the file and the problem.
GpRegressor LoadGp(const std::string& path);

}  // namespace ecotraj::learning
