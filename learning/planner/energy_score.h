// The planner's energy score of a candidate trajectory: the electrical energy
//     E = int_0^tf sum_i r_i u_i^2 + v_i u_i dt,   u = RNEA(q, v, a) + friction (inverse dynamics),
// evaluated through the oracle's energy identity (ocp/min_energy_problem.h):
//     E = int_0^tf (u^T R u + v^T tau_friction) dt + V(q(tf)) - V(q(0)) + T(tf) - T(0),
// V the potential energy (int v^T g dt exactly) and T = v^T M v / 2 the kinetic energy. The
// integral uses the quadrature rule of the oracle's energy evaluator (ocp/energy.h): `intervals`
// equal intervals of 8 Gauss-Legendre nodes over [0, tf]. Exact integration gives the same E;
// the identity drops the zero-mean term v^T (M a + C v), which a coarse rule resolves worst for
// candidates with fast wiggles.
//
// Trajectories, at the nodes xi_g (g < num_nodes()) of a Prediction (candidate_predictor.h), with
// xi = t / tf and p the cubic prior (ocp/prior.h):
//   residual models  q = p + r, v = (p' + r') / tf, a = (p'' + r'') / tf^2 ('= d/dxi): ends at
//                    q0, qf at rest, so V(q(tf)) - V(q(0)) = V(qf) - V(q0) (TaskPotential) and
//                    T(0) = T(tf) = 0;
//   naive models     q = y, v = y' / tf, a = y'' / tf^2: ends anywhere, so the prediction's
//                    columns num_nodes() and num_nodes() + 1 (xi = 0 and 1) give V and T there;
//   the prior        q = p (no prediction).
// Units: J, with tf in s and q in rad.
#pragma once

#include <Eigen/Core>

#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/model.h"
#include "ecotraj/dynamics/rnea_batch.h"
#include "ecotraj/learning/planner/candidate_predictor.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::learning {

/// Per-thread buffers of the score: the dynamics workspace, one node's state, and the states and
/// torques of a chunk of kChunk nodes (n x kChunk) for the batched inverse dynamics.
struct EnergyScoreWorkspace {
  static constexpr int kChunk = 16;
  explicit EnergyScoreWorkspace(const dynamics::Model& model);
  dynamics::Data data;
  Eigen::VectorXd q, v, a, mv;
  Eigen::MatrixXd qs, vs, as, taus, frictions;
};

class EnergyScore {
 public:
  /// The rule with `intervals` >= 1 Gauss intervals; `model` must outlive the score.
  EnergyScore(const dynamics::Model& model, int intervals);
  EnergyScore(const dynamics::Model&& model, int intervals) = delete;

  const dynamics::Model& model() const { return *model_; }
  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  /// The nodes xi_g on [0, 1] and their weights (sum 1); the rule on [0, tf] is tf xi_g, tf w_g.
  const Eigen::VectorXd& nodes() const { return nodes_; }
  const Eigen::VectorXd& weights() const { return weights_; }

  /// V(qf) - V(q0), J.
  double TaskPotential(const ocp::Task& task, EnergyScoreWorkspace* ws) const noexcept;
  /// The score of `prediction` (nullptr: the cubic prior) for `task`, J; task_potential from
  /// TaskPotential(task). residual: whether the prediction is a residual (or q itself).
  /// The prediction holds this rule's nodes in columns [first, first + num_nodes()) (and, for a
  /// naive model, xi = 0 and 1 in the two columns after them). With `torques` and
  /// `velocities` (n x num_nodes(), both or neither) the nodes' u and v are written there.
  double Score(const ocp::Task& task, double task_potential, const Prediction* prediction,
               bool residual, EnergyScoreWorkspace* ws, int first = 0,
               Eigen::MatrixXd* torques = nullptr,
               Eigen::MatrixXd* velocities = nullptr) const noexcept;

 private:
  const dynamics::Model* model_;
  dynamics::RneaBatch rnea_;  // the nodes' torques, a chunk of nodes per call
  Eigen::VectorXd nodes_, weights_;
};

}  // namespace ecotraj::learning
