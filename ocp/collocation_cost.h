// One quadrature node of the oracle's least-squares problem (internal to ocp/; see
// min_energy_problem.h for the formulation). Kept out of public headers: it includes Ceres.
#pragma once

#include <ceres/cost_function.h>
#include <ceres/evaluation_callback.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/model.h"
#include "ecotraj/dynamics/rnea_batch.h"
#include "ecotraj/ocp/bspline.h"
#include "ecotraj/ocp/limits.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::ocp {

/// A Gauss node: xi, weight on [0, 1], the first non-zero basis index and the basis values.
struct CollocationNode {
  double xi = 0.0;
  double weight = 0.0;
  int first = 0;
  double n0[BSplineBasis::kMaxDegree + 1] = {};
  double n1[BSplineBasis::kMaxDegree + 1] = {};
  double n2[BSplineBasis::kMaxDegree + 1] = {};
};

/// All Gauss nodes of a basis, `points` per B-spline interval.
class CollocationGrid {
 public:
  CollocationGrid(const BSplineBasis& basis, int points);
  const std::vector<CollocationNode>& nodes() const { return nodes_; }

 private:
  std::vector<CollocationNode> nodes_;
};

/// sign(v) sqrt(v tanh(v / eps)) and its derivative: smooth, and its square is the Coulomb energy
/// density v tanh(v / eps).
double SignedCoulombRoot(double v, double eps, double* derivative);

/// The Coulomb energy density of a joint whose total motion has sign sigma, as two squares:
///     sigma != 0:  r_0^2 + r_1^2 = eps (f(x) - sigma x + kappa),  f(x) = x tanh x,  x = v / eps,
///                  r_1 = sqrt(eps) gamma tanh x,
///                  r_0 = sqrt(eps) sqrt(f(x) - sigma x + kappa - gamma^2 tanh^2 x),
///     sigma == 0:  r_0 = SignedCoulombRoot(v, eps), r_1 = 0,
/// with kappa = 3.0 and gamma^2 = 0.8 (r_0^2 >= 2.18 eps for all x). kappa only adds a constant
/// to the cost; in the compressed layout (CollocationCost) it sets how low the curvature its
/// friction row can carry may go, c'^2 / (2 c) with c the friction energy: at x = 0 a quarter
/// of the friction energy's own curvature divided by kappa. Where the Coulomb torque's term
/// makes the true curvature smaller, a larger kappa lets the model follow it further: mean
/// Levenberg-Marquardt iterations of 3 x 16 seeded UR5e tasks (seeds 42, 7, 99) 10.85 with
/// kappa = 1, 9.54 (2), 9.29 (3), 9.43 (4), the same optima.
/// Why: the quadrature integrates v exactly, so sum_k w_k sigma v_k = sigma (qf - q0) is the same
/// for every trajectory and the shift by -sigma v + kappa leaves the optimum unchanged; it removes
/// the huge Gauss-Newton curvature that sqrt(f) ~ sqrt|v| puts on every node moving in the task's
/// direction, where f is in fact linear. A single shifted root would have zero Gauss-Newton
/// curvature where f'(x) = sigma, inside the convex transition |x| < 1.2 where the true
/// curvature is largest; r_1 restores it and vanishes with it for |x| >> 1. On the UR5e this
/// halves the Levenberg-Marquardt iterations (experiments/benchmarks/oracle_benchmark).
/// `tanh_x` (optional) receives tanh(v / eps).
void CoulombResidualPair(double v, double eps, double sigma, double residual[2],
                         double derivative[2], double* tanh_x = nullptr);
constexpr double kCoulombPairShift = 3.0;
constexpr double kCoulombCurvature = 0.894427190999916;  // gamma = sqrt(0.8)

/// One augmented-Lagrangian hinge row of a limit g <= 0 at a point (min_energy_problem.h):
///     g = (sign x - bound) / scale,   x = u_i (torque), v_i (velocity) or q_i (position),
///     residual = sqrt(mu) max(0, g + lambda / mu),
/// so that half its square is the PHR term (mu / 2) max(0, g + lambda / mu)^2 up to a constant.
/// `lambda` and `mu` point into the outer loop's state, read at every evaluation.
struct LimitHinge {
  int joint = 0;
  LimitKind kind = LimitKind::kTorque;
  double sign = 1.0;   ///< +1: x <= bound, -1: -x <= bound
  double bound = 0.0;  ///< effort, velocity, upper or -lower (possibly tightened)
  double scale = 1.0;  ///< effort, velocity or 1 (position, rad)
  const double* lambda = nullptr;
};

/// At most 6 hinge rows (two sides of three kinds) per joint, for dynamics::kMaxMovableJoints.
constexpr int kMaxHingeRows = 6 * 64;

/// The oracle's problems' evaluation callback (ceres::Problem::Options::evaluation_callback):
/// it spots the Jacobian Ceres asks for after the last iteration a solve's budget allows, which
/// nothing uses, so that the costs skip it. Ceres' trust-region loop (Levenberg-Marquardt, no
/// inner iterations, no line search: the oracle's settings) evaluates at most one candidate per
/// iteration, the cost alone (PrepareForEvaluation(false, true)), and after an accepted step the
/// Jacobian there (PrepareForEvaluation(true, false)); then it checks the iteration budget first
/// and stops, using that Jacobian only for the last iteration's gradient norm in its summary.
/// So once `max_iterations` candidates have been evaluated, a Jacobian request is the last one:
/// skip() is true for it, and a CollocationCost attached to this callback (SetFinalJacobianSkip)
/// then evaluates its residuals alone and writes zero Jacobians. The solve's iterations, steps,
/// final point and cost are the same (tests/ocp/collocation_cost_test.cc solves with and without
/// it); the summary's last gradient norm reads 0. A solve that converges before its budget never
/// skips. One callback per problem; Reset before every solve.
class FinalJacobianSkip final : public ceres::EvaluationCallback {
 public:
  /// Before a solve with this iteration budget (Solver::Options::max_num_iterations; <= 0:
  /// never skip).
  void Reset(int max_iterations) {
    budget_ = max_iterations;
    candidates_ = 0;
    skip_ = false;
  }
  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override {
    if (!evaluate_jacobians && new_evaluation_point) ++candidates_;
    skip_ = evaluate_jacobians && budget_ > 0 && candidates_ >= budget_;
    skipped_ += skip_;
  }
  bool skip() const { return skip_; }
  /// Jacobian evaluations skipped since construction.
  int skipped() const { return skipped_; }

 private:
  int budget_ = 0, candidates_ = 0, skipped_ = 0;
  bool skip_ = false;
};

/// Residuals of one node for the free coefficient columns in its support. Parameter block b is
/// the n-vector c_j of basis slot slots[b] (j = node.first + slots[b]). Residual layout: n torque
/// rows sqrt(w r_i) u_i (u = RNEA + friction), then one row sqrt(w f_v,i) v_i per joint with
/// f_v > 0, then two rows sqrt(w f_c,i) CoulombResidualPair(v_i) per joint with f_c > 0
/// (w = weight * tf); with `energy` false (a point that only carries limits) none of these.
/// Then one row per LimitHinge, sharing the torque derivatives du/dc of the torque rows.
/// One cost for all rows: Ceres forms J^T J per residual block, and splitting
/// the velocity-only rows into blocks of their own measured slower.
///
/// `compressed` (the oracle's layout): the friction rows of joint i (viscous, Coulomb pair) all
/// depend on v_i alone, so their Jacobian rows are d_l a with scalars d_l (a = dv_i/dc), and
/// their energy c_i(v_i) = (1/2) sum_l r_l^2 has the gradient c_i' a = (sum_l r_l d_l) a. They
/// are replaced by one row per friction joint, residual rho_i = c_i' / sqrt(H_i) and Jacobian
/// sqrt(H_i) a, and one last row with the remainder sqrt(sum r_l^2 - sum rho_i^2) and a zero
/// Jacobian. The cost and the gradient J^T r are exactly those of the full layout; the curvature
/// H_i a a^T that J^T J gets is
///     viscous only:  H_i = w f_v (the Gauss-Newton value, exact: the energy is quadratic),
///     with Coulomb:  H_i = max(c_i'', c_i'^2 / (2 c_i)),  f(x) = x tanh x,  x = v / eps,
///                    c_i'' = w f_v + w f_c f''(x) / (2 eps) + T_i,
///                    T_i = (d cost / d u_i) f_c tanh''(x) / eps^2,
/// the exact curvature of the friction energy wherever rows can carry it (the bound keeps
/// rho_i^2 <= sum r_l^2, so the remainder is real). Gauss-Newton's own curvature of the Coulomb
/// pair, sum_l d_l^2, overestimates c_i'' where the energy grows linearly in v (against the
/// motion's direction, and past the transition), and Levenberg-Marquardt then converges
/// linearly (accepted steps with a model ratio of ~1.75 on the UR5e): the exact curvature cuts
/// the UR5e iterations from 18.8 to 12.7 on the benchmark tasks, to the same optima. T_i is the
/// curvature Gauss-Newton leaves out of the torque rows (and torque hinges) along the same
/// direction a: u_i contains f_c tanh(v_i / eps), and its second derivative times
/// d cost / d u_i (the torque row's residual times sqrt(w r_i), plus each torque hinge on joint
/// i that is on, its residual times sqrt(mu) sign / scale) is large inside the transition (it
/// scales with u_i / f_c) and of either sign; with it the UR5e
/// benchmark tasks take 9.1 iterations instead of 12.7, and 7.3 with kappa = 3
/// (CoulombResidualPair), to the same optima. The layout
/// has n + joints with friction + 1 rows per node (13 instead of 24 on the UR5e). Its rows are
/// a square root of that model, not the derivatives of its residuals: a GradientChecker does not
/// apply (tests compare it with the full layout).
class CollocationCost : public ceres::CostFunction {
 public:
  CollocationCost(const dynamics::Model& model, const Task& task, const CollocationNode& node,
                  const std::vector<int>& slots, std::vector<LimitHinge> hinges = {},
                  const double* mu = nullptr, bool energy = true, bool compressed = false);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  /// Re-targets the cost to another task of the same robot (prior, weights, signs): the row
  /// layout stays the same, so a Ceres problem built on it can be solved again.
  void SetTask(const Task& task);

  /// Compressed layout with friction: the remainder row (zero Jacobian) left out of the rows;
  /// its square is kept for remainder2() instead (StackedCost folds the remainders of its parts
  /// into one row). Call before the cost is used. Returns whether there is a remainder.
  bool FoldRemainderOut();
  /// The square of the remainder row at the last Evaluate (after FoldRemainderOut).
  double remainder2() const { return remainder2_; }

  /// Skip the Jacobians `skip` flags (nullptr: never skip; the default). `skip` must be the
  /// evaluation callback of the problem this cost is in, and outlive the cost's use.
  void SetFinalJacobianSkip(const FinalJacobianSkip* skip) { skip_ = skip; }

 private:
  const dynamics::Model& model_;
  CollocationNode node_;
  std::vector<int> slots_;
  std::vector<LimitHinge> hinges_;
  const double* mu_;
  bool energy_;
  bool compressed_;
  bool needs_torque_;
  int energy_rows_ = 0;
  double tf_;
  Eigen::VectorXd prior_q_, prior_v_, prior_a_;
  Eigen::VectorXd sqrt_r_;  // sqrt(w r_i)
  std::vector<int> viscous_joints_, coulomb_joints_;
  Eigen::VectorXd sqrt_fv_, sqrt_fc_;  // per listed joint
  Eigen::VectorXd coulomb_sigma_;      // sign(qf_i - q0_i) per Coulomb joint
  std::vector<int> friction_joints_;   // joints with viscous or Coulomb rows (compressed layout)
  std::vector<int> viscous_of_, coulomb_of_;  // per friction joint: its index in those lists, -1
  mutable dynamics::Data data_;
  mutable Eigen::VectorXd q_, v_, a_;
  // The rows' derivatives with respect to q, v and a at the evaluated node (rows x n, the
  // layout of a Jacobian block): a slot's block is n0 Gq + (n1 / tf) Gv + (n2 / tf^2) Ga.
  using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  mutable RowMajorMatrix gq_, gv_, ga_;
  mutable Eigen::VectorXd dphi_;
  mutable Eigen::VectorXd friction_gain_;   // G per friction joint (compressed layout)
  mutable Eigen::VectorXd cost_by_torque_;  // d cost / d u_i of the rows linear in u_i
  bool fold_remainder_ = false;
  mutable double remainder2_ = 0.0;
  const FinalJacobianSkip* skip_ = nullptr;

  void EvaluateCompressedFriction(double* rows) const;  // from v_: rho rows and the remainder

  // Evaluate's halves, for StackedCost's batched torques: the node's q, v, a into q_, v_, a_;
  // then everything after the torque (data_.tau, and data_'s derivatives with jacobians, set).
  friend class StackedCost;
  void FillState(double const* const* parameters) const;
  bool EvaluateFromTorque(double* residuals, double** jacobians) const;
};

/// Several CollocationCosts over the same parameter blocks (the Gauss nodes of one B-spline
/// interval share its support) as one residual block: their rows stacked in order, except that
/// the compressed layout's remainder rows (zero Jacobians) are folded into one last row,
/// sqrt(sum of their squares). The same cost, gradient and Gauss-Newton matrix as the parts;
/// Ceres' per-block work (evaluation bookkeeping, Jacobian writes, the normal matrix's block
/// products) is done once per interval instead of once per node, over fewer rows. The parts
/// stay reachable (parts()) to be re-targeted. Without Jacobians the parts' torques are computed
/// together (dynamics::RneaBatch).
class StackedCost : public ceres::CostFunction {
 public:
  /// Every part has the same parameter blocks (at most BSplineBasis::kMaxDegree + 1, as every
  /// CollocationCost has); at least one part.
  explicit StackedCost(std::vector<std::unique_ptr<CollocationCost>> parts);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;
  const std::vector<std::unique_ptr<CollocationCost>>& parts() const { return parts_; }

 private:
  std::vector<std::unique_ptr<CollocationCost>> parts_;
  bool remainder_ = false;  // the last row holds the parts' folded remainders
  bool batched_ = false;    // every part needs the torque: residuals through rnea_
  std::unique_ptr<dynamics::RneaBatch> rnea_;
  mutable Eigen::MatrixXd q_, v_, a_, tau_;  // n x parts: the parts' states and torques
};

}  // namespace ecotraj::ocp
