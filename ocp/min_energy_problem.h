// The oracle: the fixed-time, rest-to-rest minimum-energy OCP
//     minimise  E = int_0^tf sum_i (r_i u_i^2 + v_i u_i) dt
//     s.t.      u = ID(q, v, a) (RNEA + friction),  q(0) = q0, q(tf) = qf, v(0) = v(tf) = 0,
// solved as an exact, unconstrained Ceres least-squares problem.
//
// 1. Inverse-dynamics collocation: q(t) = p(t) + r(xi) (residual_spline.h) satisfies the boundary
//    conditions for any coefficients, and u is computed from q by inverse dynamics at every
//    quadrature node, so the dynamics hold exactly and nothing is penalised.
// 2. Energy identity: for rest-to-rest motion int v.u dt = V(qf) - V(q0) + int v.tau_friction dt,
//    so E = int (u^T R u + f_v v^2 + f_c v tanh(v/eps)) dt + const, a sum of squares. Residuals
//    per Gauss node k (weight w_k, s) and joint i:
//        sqrt(w_k r_i) u_i,   sqrt(w_k f_v,i) v_i,   sqrt(w_k f_c,i) (psi_0(v_i), psi_1(v_i)),
//    with psi_0^2 + psi_1^2 = v tanh(v/eps) - sigma_i v + const (collocation_cost.h: the shift by
//    the sign sigma_i of the joint's motion integrates to a constant and gives Levenberg-Marquardt
//    a Gauss-Newton model close to the true curvature).
// Jacobians are analytic: d u / d c_j = dtau/dq N_j + dtau/dv N_j'/tf + M N_j''/tf^2, from
// dynamics/rnea_derivatives.h. Each node touches degree+1 coefficient columns, so the Jacobian is
// block-banded; Ceres' Levenberg-Marquardt solves it with SPARSE_NORMAL_CHOLESKY (SuiteSparse)
// or, for small problems (<= 40 unknowns), dense Cholesky. Every solution is also re-simulated by
// the CVODES verifier (verifier.h) unless OracleOptions::verify is false. The reported energy is
// always EvaluateEnergy's signed integral of P, never the solver's cost.
//
// Joint limits (OracleOptions::limits, on by default; dynamics::JointLimits):
//     |u_i| <= effort_i,   |v_i| <= velocity_i,   lower_i <= q_i <= upper_i
// held at every Gauss node and at every breakpoint of the spline (where a piecewise-polynomial
// torque or velocity most often peaks between nodes), then checked densely (limits.h).
// 1. The unconstrained problem is solved first. If its optimum passes the dense check it is the
//    answer: no limit is active, and the cost is that of the unconstrained solve plus one check
//    (a limit the check's screen shows broken needs no dense pass: ScreenShowsViolation).
// 2. Otherwise an augmented Lagrangian (Powell-Hestenes-Rockafellar), staying in Ceres: every
//    limit at every point is g = (sign x - bound) / scale <= 0 (x = u_i, v_i or q_i; scale =
//    effort, velocity or 1 rad), and the least-squares problem gets one hinge residual
//        sqrt(mu) max(0, g + lambda / mu)
//    per limit near activity (lambda > 0 or g > -limits_candidate_band), with analytic
//    Jacobians from the same du/dc the torque residuals compute (collocation_cost.h). Each outer
//    iteration solves it warm-started from the last iterate, then sets
//    lambda <- max(0, lambda + mu g), and multiplies mu by 10 unless the largest violation fell
//    by 4x. It stops when the largest violation at the points is <= limits_tolerance and the
//    dense check passes; an excess found only between the points tightens that limit by twice
//    the excess (at most 3 times). Why this and not an exact (L1) penalty: the L1 penalty's
//    kink has no least-squares form, so Ceres' Gauss-Newton model would not see it, whereas
//    the PHR hinge is a residual whose square is C1, its optimum is the exact constrained
//    optimum for finite mu once lambda is right (no mu -> infinity ill-conditioning), and the
//    inner problems keep the block-banded structure and the warm start (one residual block per
//    support, as the unconstrained problem: an interval's nodes and the breakpoint at its start;
//    Levenberg-Marquardt's damping diagonal capped, so the hinge rows' large columns do not hold
//    the steps along an active limit short).
// 3. When the violation stops falling at the largest penalty (mu0 * limits_max_penalty_growth)
//    or the outer iterations run out, the status is kInfeasible, and the solution carries the
//    iterate with the smallest violation reached and its dense check. The rule: a solution is
//    never kConverged with a limit exceeded by more than LimitCheckOptions' tolerance (0.1 %)
//    on the dense check.
#pragma once

#include <cmath>
#include <memory>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/limits.h"
#include "ecotraj/ocp/residual_spline.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/ocp/verifier.h"

namespace ecotraj::ocp {

struct OracleOptions {
  /// The largest resolution accepted: far past where the energy stops changing (the default's
  /// energy is within the README's tolerance of 48 segments), and its memory stays bounded.
  static constexpr int kMaxSegments = 1000;

  int degree = 5;             ///< B-spline degree of the residual, in [2, 7]
  int segments = 12;          ///< B-spline intervals on [0, 1] (the resolution), <= kMaxSegments
  double knot_grading = 0.9;  ///< in [0, 1): end intervals shrink by 1 - grading (bspline.h)
  /// Gauss points per interval; 0 = max(2, degree - 1), which integrates v exactly (needed by
  /// the Coulomb residual's shift) and u^2 exactly for a linear system.
  int quadrature_points = 0;
  int max_iterations = 500;
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  double max_solver_time_s = 1e6;
  enum class LinearSolver { kAuto, kDenseNormalCholesky, kDenseQr, kSparseNormalCholesky };
  LinearSolver linear_solver = LinearSolver::kAuto;  ///< kAuto: dense up to 40 unknowns
  int num_threads = 1;
  EnergyOptions energy;  ///< for the reported energies
  /// Compute the reported energies (EvaluateEnergy's adaptive quadratures, after the solve and
  /// not part of it): of the solution (OracleSolution::energy) and of the cubic prior
  /// (prior_energy, and so saving()). false leaves that report zero, for a caller that needs
  /// only the trajectory or scores it itself (the refine path skips the prior's). The
  /// solution's energy is computed anyway when `verify` is on (the check compares with it).
  bool solution_energy = true;
  bool prior_energy = true;
  bool verify = true;  ///< re-simulate every solution with CVODES (verifier.h)
  VerificationOptions verification;
  /// Hold the robot's joint limits (see the file comment); false: ignore them (the
  /// unconstrained OCP, no limits report).
  bool limits = true;
  LimitCheckOptions limit_check;           ///< the dense check and its 0.1 % tolerance
  double limits_tolerance = 1e-7;          ///< largest g accepted at the points (relative; rad)
  int limits_max_outer_iterations = 30;    ///< augmented-Lagrangian outer iterations
  double limits_max_penalty_growth = 1e9;  ///< mu stops at mu0 times this: then infeasible
  double limits_candidate_band = 0.2;      ///< hinge rows for limits with g > -band (or lambda > 0)

  bool IsValid(std::string* error) const;
  /// The Gauss points per interval actually used.
  int QuadraturePoints() const;
};

/// How a solve ended (the status convention is in dynamics/base/error.h).
enum class SolveStatus {
  kConverged,           ///< Ceres met a convergence tolerance and, with verification on, the
                        ///< simulation check passed
  kNoConvergence,       ///< iteration or time budget exhausted: not an optimum
  kFailed,              ///< numerical failure (e.g. non-finite torques)
  kVerificationFailed,  ///< Ceres converged but the simulation check did not pass
                        ///< (verifier.h): the result is not a trajectory to trust
  kInfeasible,          ///< the limits could not be held within tolerance (OracleOptions::limits);
                        ///< the solution is the iterate with the smallest violation reached
};

/// The status's stable name: "converged", "no_convergence", "failed", "verification_failed",
/// "infeasible".
const char* ToString(SolveStatus status);

struct OracleSolution {
  SolveStatus status = SolveStatus::kFailed;
  std::string message;       ///< Ceres' termination message, or why it failed
  int iterations = 0;        ///< Levenberg-Marquardt iterations (successful + unsuccessful), all
                             ///< solves
  int outer_iterations = 0;  ///< constrained (augmented-Lagrangian) solves after the first one
  double solve_time_s = 0;   ///< wall time of the problem set-up, the Ceres solves and the
                             ///< limit checks
  double energy_time_s = 0;  ///< wall time of the reported energies' quadratures
  double initial_cost = 0;   ///< Ceres cost (half the sum of squares) at the start
  double final_cost = 0;
  std::shared_ptr<ResidualSplineTrajectory> trajectory;  ///< the solution (or last iterate)
  EnergyReport energy;                                   ///< of the solution
  EnergyReport prior_energy;                             ///< of the cubic prior of the same task
  bool verified = false;      ///< `verification` was computed (OracleOptions::verify)
  Verification verification;  ///< the CVODES re-simulation of the solution
  LimitsReport limits;        ///< dense check of the solution (checked: OracleOptions::limits on
                              ///< and the robot has limits)

  /// Converged and, when verification was on, verified: the only status to trust.
  bool converged() const { return status == SolveStatus::kConverged; }
  /// (prior_energy - energy) / |prior_energy|: 1 - energy / prior_energy for the usual positive
  /// prior energy, and still positive when the optimum regenerates more than the prior does.
  /// 0 when the prior needs no energy at all (q0 = qf without gravity: nothing to save).
  double saving() const {
    if (prior_energy.energy_j == 0.0) return 0.0;
    return (prior_energy.energy_j - energy.energy_j) / std::abs(prior_energy.energy_j);
  }
};

class MinEnergyOracle;

/// The unconstrained least-squares problem of one robot at one resolution, kept between solves:
/// the collocation nodes, their supports, one CollocationCost per node and the ceres::Problem
/// over a coefficient buffer, built once and re-targeted to each task (prior, time, weights,
/// signs of motion) instead of rebuilt. Pass one to MinEnergyOracle's Solve calls that solve
/// many tasks or refine often; without one every call builds its own. The result is the same
/// either way (tests/ocp/oracle_workspace_test.cc). Ceres still analyses the problem in every
/// Solve (its preprocessor and linear solver are not kept by Ceres 2.1's API).
///
/// A default-constructed workspace is empty; a Solve call builds it for its oracle, and rebuilds
/// it when an oracle of another model, degree, segment count, knot grading or quadrature uses it.
/// It refers to the oracle's dynamics::Model, which must outlive its use. Not thread-safe: one
/// workspace per thread (the oracle itself is shared freely). The augmented-Lagrangian solves of
/// active limits still build their problems per call (their rows change between iterations).
class OracleWorkspace {
 public:
  OracleWorkspace();
  ~OracleWorkspace();
  OracleWorkspace(OracleWorkspace&&) noexcept;
  OracleWorkspace& operator=(OracleWorkspace&&) noexcept;
  OracleWorkspace(const OracleWorkspace&) = delete;
  OracleWorkspace& operator=(const OracleWorkspace&) = delete;

  /// Times it was built (0: empty); a second oracle of another resolution makes it 2.
  int builds() const { return builds_; }

 private:
  friend class MinEnergyOracle;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int builds_ = 0;
};

class MinEnergyOracle {
 public:
  /// Throws InvalidArgument when !options.IsValid().
  MinEnergyOracle(const dynamics::Robot& robot, const OracleOptions& options = {});

  /// Solves from the cubic prior (zero residual). Throws InvalidArgument for a task that
  /// fails CheckTask; numerical trouble is reported in the status.
  /// `workspace` (optional, see OracleWorkspace) is used and kept for the next call.
  OracleSolution Solve(const Task& task, OracleWorkspace* workspace = nullptr) const;

  /// Solves from a warm start: any trajectory of the same task, projected onto the spline (a
  /// least-squares fit to its positions at 3 points per spline interval,
  /// ResidualSplineTrajectory::FitTo: 3 times the free coefficients; 8 points fit a learned plan
  /// to the same energy after the solve, at 2.7 times the cost of evaluating it).
  OracleSolution Solve(const Task& task, const Trajectory& warm_start,
                       OracleWorkspace* workspace = nullptr) const;

  /// Solves from given free coefficients (n x (K-4)), e.g. a previous solution's.
  OracleSolution SolveFromCoefficients(const Task& task, const Eigen::MatrixXd& free,
                                       OracleWorkspace* workspace = nullptr) const;

  const OracleOptions& options() const { return options_; }
  const dynamics::Robot& robot() const { return robot_; }

 private:
  const dynamics::Robot& robot_;
  OracleOptions options_;
};

}  // namespace ecotraj::ocp
