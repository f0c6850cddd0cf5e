// Fitting a ResidualNetwork with Ceres: full-batch L-BFGS through ceres::GradientProblemSolver.
//
// Objective, with targets t normalised by the model's output normaliser and m_k = s(xi_k) for
// the residual model (1 for the naive one):
//     L(w) = 1/(N n) sum_k sum_i (m_k o_i(x~_k) - t_ki)^2 + (lambda / 2) mean_j(W_j^2),
// the weight decay lambda acting on the weights (not the biases). The gradient is exact
// (back-propagation, mlp.h). Early stopping: the test loss is evaluated after every iteration
// and the parameters with the lowest test loss are kept; training stops after `patience`
// iterations without improvement. Training can start from given parameters (fine-tuning); the
// normalisers are then kept.
#pragma once

#include <string>
#include <vector>

#include "learning/residual_dataset.h"
#include "learning/residual_network.h"

namespace ecotraj::learning {

struct NnTrainOptions {
  double weight_decay = 1e-2;  ///< lambda
  int max_iterations = 2000;   ///< L-BFGS iterations
  int patience = 100;          ///< early stopping; 0 disables it
  unsigned seed = 1;           ///< initial weights (ignored when fine-tuning)
  bool fine_tune = false;      ///< start from the model's parameters and normalisers
  int lbfgs_rank = 20;
};

struct NnTrainReport {
  std::vector<double> train_loss;  ///< objective per iteration (index 0 = initial)
  std::vector<double> test_loss;   ///< data term on the test set per iteration
  int iterations = 0;
  int best_iteration = 0;
  double train_rmse = 0.0;  ///< of the prediction (rad), best parameters
  double test_rmse = 0.0;
  double time_s = 0.0;
  std::string message;  ///< Ceres' termination message
};

/// Trains `network` on `train`, early-stopping on `test` (may be empty: no early stopping).
/// Throws std::invalid_argument for mismatched sizes or invalid options.
NnTrainReport TrainNetwork(ResidualNetwork* network, const ResidualDataset& train,
                           const ResidualDataset& test, const NnTrainOptions& options);

/// The data term and its gradient for given parameters (exposed for gradient tests).
double NetworkLoss(const ResidualNetwork& network, const ResidualDataset& data, double weight_decay,
                   const Eigen::VectorXd& parameters, Eigen::VectorXd* gradient);

}  // namespace ecotraj::learning
