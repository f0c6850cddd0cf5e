// The polish (beyond the paper): Gauss-Newton steps on the energy score (energy_score.h) around
// the best candidate b of a plan, over the residual
//
//     r(x) = diag(1 + a) r_b + sum_{k != b} w_k (r_k - r_b) + sum_{j, k < K} c_jk s(xi) P_k(2 xi -
//     1) e_j,
//
// x = (a, w, c): a per joint (n), w per other candidate (only with PlannerOptions::
// polish_candidates), c per joint and basis degree (K = polish_basis; P_k the Legendre
// polynomials, s = xi^2 (1 - xi)^2). r is linear in x and x = 0 is the best candidate; every
// direction vanishes with its xi-derivative at xi = 0 and 1, so the boundary conditions hold
// for any x.
//
// The score here is the polish's rule (Planner::polish_score(): PlannerOptions::polish_intervals,
// finer than the rule the candidates are ranked with, or that rule itself); with its own rule the
// best candidate is first scored on it (PlanResult::unpolished_energy_j).
//
// A step solves (H + ridge) dx = -g with the Gauss-Newton model of the score from the
// inverse-dynamics derivatives at the rule's nodes (u ~ u(x) + J dx, J = dtau/dq dq/dx +
// dtau/dv dv/dx + M da/dx):
//     g = 2 sum_g w_g J^T R u + sum_g w_g phi'(v) dv/dx      (exact; phi = v tau_friction(v)),
//     H = 2 sum_g w_g J^T R J + sum_g w_g 2 tau_friction'(v) (dv/dx)^T (dv/dx).
// Only the first step forms this model; the later ones are chord steps (unless
// PlannerOptions::polish_relinearize): the last model's H and J with g at the current
// combination, from the torques and velocities its score computed. A step is kept when it
// scores lower (else halved, at most twice); a chord step without gain is followed by a full
// step at the kept combination, a full step without gain ends the iterations. So the returned
// trajectory never scores above the best candidate. Residual models only.
//
// Sizes: m = PolishDirections::size() = n + (candidates - 1 with polish_candidates) + n K.
#pragma once

#include <Eigen/Core>

#include "ecotraj/learning/planner/candidate_predictor.h"

namespace ecotraj::learning {

class Planner;
struct PlannerWorkspace;

inline constexpr int kMaxPolishBasis = 8;  ///< largest PlannerOptions::polish_basis

/// The directions of the polish, in the order of x above.
class PolishDirections {
 public:
  PolishDirections(int nv, int candidates, int basis, bool span)
      : n_(nv), candidates_(candidates), basis_(basis), span_(span) {}
  int size() const { return n_ + num_span() + n_ * basis_; }
  /// The other candidates' directions r_k - r_b (0 without polish_candidates).
  int num_span() const { return span_ ? candidates_ - 1 : 0; }
  int basis() const { return basis_; }  ///< K
  bool span() const { return span_; }
  /// The basis s(xi) P_k(2 xi - 1) (part 0) and its first two xi-derivatives (parts 1, 2) at
  /// points xi, K x points each (the Planner tabulates its evaluation points).
  void Tabulate(const Eigen::VectorXd& xi);
  const Eigen::MatrixXd& table(int part) const { return table_[part]; }

 private:
  int n_, candidates_, basis_;
  bool span_;
  Eigen::MatrixXd table_[3];
};

/// Per-thread buffers of the polish (part of PlannerWorkspace), sized at construction for
/// `nodes` nodes of the polish's rule.
struct PolishWorkspace {
  PolishWorkspace(const PolishDirections& directions, int nv, int candidates, int capacity,
                  int nodes);
  /// The combination r(x) for the coefficients below, at the points of its last evaluation.
  Prediction combination;
  // n x m at one node: the directions' velocities (dir_v; q and a only for the span's
  // directions, which move every joint) and J.
  Eigen::MatrixXd dir_q, dir_v, dir_a, jac;
  Eigen::MatrixXd rows, rows_t;  // n nodes x m: sqrt(2 w r_i) J_i per node and joint; transposed
  Eigen::MatrixXd product;       // m x m: rows^T rows
  // n x (1 + span + K), a row per joint: the directions that move joint i, ascending.
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> moving;
  Eigen::MatrixXd normal, factor;         // m x m: H and its factor
  Eigen::VectorXd gradient, step, trial;  // m
  Eigen::VectorXd scale;                  // n: 1 + a
  Eigen::VectorXd weight;                 // per candidate: w_k (0 for b)
  Eigen::MatrixXd basis;                  // n x K: c
  // n x nodes: u and v at the polish rule's nodes of the last accepted combination and of the
  // last trial (the chord steps' gradient); n nodes: the Joule term's sqrt(2 w r_i) u_i.
  Eigen::MatrixXd torques, velocities, trial_torques, trial_velocities;
  Eigen::VectorXd joule;
};

/// The polish of a planned workspace (Plan calls it after scoring): sets ws->result's energy_j
/// and unpolished_energy_j on the polish's rule (a non-finite energy_j: the prediction is not
/// finite there), and on success returned = Planner::kPolished with the combination at the
/// evaluation points before the output midpoints (Planner::planned_points()) in
/// ws->polish.combination. Allocates nothing.
void PolishBest(const Planner& planner, PlannerWorkspace* ws) noexcept;

/// The combination for the coefficients in ws->polish at xi[0..count), from the candidates'
/// predictions at the same points (ws->prediction), into ws->polish.combination; with
/// PredictionParts::kValues its y alone (from the candidates' y).
void CombinePolished(const Planner& planner, PlannerWorkspace* ws, const double* xi, int count,
                     PredictionParts parts = PredictionParts::kValuesAndDerivatives) noexcept;
/// The same at the planner's first `count` evaluation points (Planner::evaluation_points(), the
/// predictions' columns [0, count)), with the tabulated basis.
void CombinePolishedAtEvaluationPoints(const Planner& planner, PlannerWorkspace* ws,
                                       int count) noexcept;

/// For tests and diagnostics (they allocate; the workspace's result stays as it was): the
/// energy score of the last plan's combination r(x) (NaN for a wrong size of x, a naive model
/// or no successful plan), and the score's analytic gradient g at x = 0 (empty in those cases).
double ScorePolishCombination(const Planner& planner, PlannerWorkspace* ws,
                              const Eigen::VectorXd& x);
Eigen::VectorXd PolishGradient(const Planner& planner, PlannerWorkspace* ws);
/// The chord step's gradient at x (PlannerOptions::polish_relinearize = false): the Gauss-Newton
/// model's Jacobian at x = 0 with the torques and velocities of r(x); at x = 0 the gradient
/// itself. Empty in PolishGradient's cases and for a wrong size of x.
Eigen::VectorXd PolishChordGradient(const Planner& planner, PlannerWorkspace* ws,
                                    const Eigen::VectorXd& x);

}  // namespace ecotraj::learning
