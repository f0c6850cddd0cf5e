// Fitting a ResidualNetwork with Ceres: full-batch L-BFGS through ceres::GradientProblemSolver.
//
// Objective, with targets t normalised by the model's output normaliser and m_k = s(xi_k) for
// the residual model (1 for the naive one):
//     L(w) = 1/(N n) sum_k sum_i (m_k o_i(x~_k) - t_ki)^2 + (lambda / 2) mean_j(W_j^2),
// the weight decay lambda acting on the weights (not the biases). The gradient is exact
// (back-propagation, mlp.h). Early stopping: the test loss is evaluated after every
// `test_interval`-th iteration (0, k, 2k, ...) and the evaluated parameters with the lowest test
// loss are kept; training stops at an evaluation `patience` or more iterations after the best one.
// Training can start from given parameters (fine-tuning); the normalisers are then kept.
//
// The energy term (beyond the paper; residual models): with energy_weight mu > 0 the objective
// adds what the planner scores a member by,
//     mu (1 + sum_k (E_k(w) - P_k) / sum_k S_k),
// over the tasks k of the training rows' trajectories (at most energy_tasks of them, and
// energy_unlabelled_tasks tasks between them that need no OCP solve): E_k the
// electrical energy of the prior plus the network's residual, P_k the prior's, both by the planner
// score's identity (planner/energy_score.h: int u^T R u + v^T tau_friction dt on energy_intervals
// Gauss intervals of 8 nodes; the potential-energy terms are the same for both and cancel), and S_k
// the OCP's saving over the prior (ResidualDataset::saving_j). The term is mu (1 - the share of the
// OCP's saving the member's own plan reaches on those tasks); its gradient is exact (the analytic
// inverse-dynamics derivatives, through the network's forward mode in xi by
// Mlp::BackwardAlongInput). Early stopping then compares the test rows' data term plus the
// same term over the test rows' tasks.
//
// Subsampling: the samples along one trajectory are dense in xi (100 Hz or 50 Hz) and strongly
// correlated, so with max_samples_per_trajectory = K > 0 the data term runs over at most K rows
// per trajectory, drawn by SubsampleTrajectories with the member's seed (so ensemble members see
// different rows). The normalisers are still fitted on the whole training set, early stopping
// still evaluates the whole test set, and the reported RMSEs are over the whole sets.
#pragma once

#include <string>
#include <vector>

#include "ecotraj/learning/residual_dataset.h"
#include "ecotraj/learning/residual_network.h"

namespace ecotraj::dynamics {
struct Model;
}

namespace ecotraj::learning {

struct NnTrainOptions {
  double weight_decay = 1e-2;  ///< lambda
  int max_iterations = 2000;   ///< L-BFGS iterations
  int patience = 100;          ///< early stopping; 0 disables it
  int test_interval = 1;       ///< iterations between two test-loss evaluations
  unsigned seed = 1;           ///< initial weights (ignored when fine-tuning)
  bool fine_tune = false;      ///< start from the model's parameters and normalisers
  int lbfgs_rank = 20;
  /// Rows per trajectory the data term uses (SubsampleTrajectories, seeded by `seed`, also when
  /// fine-tuning); 0 uses every training row.
  int max_samples_per_trajectory = 0;
  /// The energy term's weight mu (0: the paper's data-only training), its Gauss intervals and
  /// the robot's dynamics (needed when mu > 0; must outlive the training).
  /// The rule must resolve the trajectory, or the network learns to hide torque between the
  /// nodes: on the UR5e, fine-tuned 60 iterations, a member on 4 intervals (the planner's score)
  /// reached 1.30 of the saving by that rule and 0.39 by a 16-interval one, two of six members
  /// on 6 intervals 0.96 / 0.99 against 0.90 / 0.89; on 8 every member's share agrees with the
  /// 16-interval rule's to 1e-4.
  double energy_weight = 0.0;
  int energy_intervals = 8;
  /// The energy term over at most this many of the training tasks, drawn with `seed` (so the
  /// members of an ensemble see different tasks); 0: all of them. The reported shares are over
  /// all the training (and test) tasks.
  int energy_tasks = 0;
  /// Tasks without an OCP solve the term also runs over, per member: each a convex combination
  /// (random weight) of two random training tasks in q0, qf and tf, drawn with `seed` (tasks
  /// between those the data holds); their energies enter the sum and the savings' sum is scaled
  /// by the task count over the labelled count. 0: none.
  int energy_unlabelled_tasks = 0;
  const dynamics::Model* energy_model = nullptr;

  /// False (with a message naming the field) unless weight_decay and energy_weight are finite
  /// and >= 0, max_iterations, test_interval, lbfgs_rank and energy_intervals >= 1, patience,
  /// max_samples_per_trajectory, energy_tasks and energy_unlabelled_tasks >= 0, and
  /// energy_model is given when energy_weight > 0.
  bool IsValid(std::string* error) const;
};

struct NnTrainReport {
  std::vector<double> train_loss;  ///< objective per iteration (index 0 = initial)
  std::vector<double> test_loss;   ///< data term on the test set per iteration (NaN if skipped)
  int iterations = 0;
  int best_iteration = 0;
  int train_samples = 0;    ///< rows in the data term (after subsampling)
  double train_rmse = 0.0;  ///< of the prediction (rad), best parameters
  double test_rmse = 0.0;
  /// With the energy term: the share of the OCP's saving the member's plan reaches on the
  /// training and the test rows' tasks (1 - term / mu), best parameters; NaN without it.
  double train_share = 0.0, test_share = 0.0;
  double time_s = 0.0;
  std::string message;  ///< Ceres' termination message
};

/// Trains `network` on `train`, early-stopping on `test` (may be empty: no early stopping).
/// Throws InvalidArgument for mismatched sizes or invalid options.
NnTrainReport TrainNetwork(ResidualNetwork* network, const ResidualDataset& train,
                           const ResidualDataset& test, const NnTrainOptions& options);

/// Rows of `data` (ascending) with at most `max_per_trajectory` per trajectory (data.trajectory).
/// A trajectory with m > K = max_per_trajectory rows, ordered by xi (ties by row), is cut into K
/// consecutive strata of floor((j+1) m / K) - floor(j m / K) rows, j = 0..K-1, and one row is drawn
/// uniformly from each stratum (std::mt19937 seeded with `seed`, trajectories in increasing id):
/// the kept rows cover the whole xi range. Trajectories with m <= K keep all their rows;
/// K = 0 keeps every row. Deterministic for a seed. Throws InvalidArgument for K < 0 or a
/// trajectory column whose size is not the number of rows.
std::vector<int> SubsampleTrajectories(const ResidualDataset& data, int max_per_trajectory,
                                       unsigned seed);

/// The data term and its gradient for given parameters (exposed for gradient tests).
double NetworkLoss(const ResidualNetwork& network, const ResidualDataset& data, double weight_decay,
                   const Eigen::VectorXd& parameters, Eigen::VectorXd* gradient);

/// The whole objective TrainNetwork minimises on `data` (every row: no subsampling), with the
/// energy term when options.energy_weight > 0, and its gradient (exposed for gradient tests).
/// Throws InvalidArgument as TrainNetwork does.
double NetworkObjective(const ResidualNetwork& network, const ResidualDataset& data,
                        const NnTrainOptions& options, const Eigen::VectorXd& parameters,
                        Eigen::VectorXd* gradient);

/// The share of the OCP's saving the network's own plan (the prior plus its residual) reaches
/// on the tasks of `data`'s trajectories, by the energy term's rule (options.energy_intervals,
/// options.energy_model): sum_k (P_k - E_k) / sum_k S_k. Throws InvalidArgument without a
/// model, for a naive network, or without the savings of the trajectories.
double NetworkEnergyShare(const ResidualNetwork& network, const ResidualDataset& data,
                          const NnTrainOptions& options);

}  // namespace ecotraj::learning
