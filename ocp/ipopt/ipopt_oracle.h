// A peer of the oracle: the same fixed-time, rest-to-rest minimum-energy OCP as
// min_energy_problem.h, posed the way a direct-transcription user would pose it (the kind of
// solver used with Rockit/CasADi) and solved by IPOPT with MUMPS. It returns the same
// OracleSolution, scored by the same energy evaluator, limits check and CVODES verifier, so its
// answers and times can be set beside the oracle's.
//
// Transcription (N intervals, nodes t_k = tf b_k, k = 0..N, b_k the breakpoints of the oracle's
// end-graded B-spline knots, bspline.h, with IpoptOptions::grading a: the end intervals are
// 1 - a times tf / N, the middle ones 1 + a times; h_k = t_{k+1} - t_k). Variables per node:
// q_k, v_k, a_k and the full joint torque u_k (friction included), 4 n per node.
//   dynamics    u_k - ID(q_k, v_k, a_k) = 0 at every node (inverse-dynamics form: RNEA +
//               friction, dynamics/rnea.h; Jacobian dtau/dq, dtau/dv, M from
//               dynamics/rnea_derivatives.h)
//   integration per interval, with a linear in t between nodes (first-order hold):
//                 (v_{k+1} - v_k) / h_k - (a_k + a_{k+1}) / 2 = 0
//                 (q_{k+1} - q_k) / h_k - (v_k + v_{k+1}) / 2 - h_k (a_k - a_{k+1}) / 12 = 0
//               i.e. trapezoidal collocation of v' = a, and of q' = v with the trapezoid's
//               end correction, both exact for a linear a.
//   objective   the electrical energy E = int sum_i r_i u_i^2 + v_i u_i dt with its mechanical
//               part by the work identity the oracle uses (rest to rest: int v.u dt =
//               V(qf) - V(q0) + int v.tau_friction dt):
//                 f = V(qf) - V(q0) + sum_k w_k sum_i r_i u_{k,i}^2
//                     + sum_k (h_k / 6) sum_i [phi_i(v_k) + 4 phi_i(v_{k+1/2}) + phi_i(v_{k+1})],
//               phi_i(v) = v tau_f,i(v), w_k = (h_{k-1} + h_k) / 2 (trapezoid), the friction
//               work by Simpson's rule with v_{k+1/2} = (v_k + v_{k+1}) / 2 + h_k (a_k - a_{k+1}) /
//               8 the cubic's own midpoint velocity (IpoptOptions::Objective::kWorkIdentity). Why
//               not the trapezoid of P at the nodes (kNodePower, kept for comparison): its
//               kinetic part sum_k w_k v_k.M a_k does not telescope, and where r is small (the
//               SCARA's 1.33e-3) IPOPT lowers it by oscillating at the node spacing; and
//               friction seen at the nodes only is dodged the same way (the UR5e's wrists move
//               with v_k = 0 at every node and a_k alternating: 25.9 J for a -7.47 J optimum).
//               The midpoint term sees that motion.
//   boundary    q_0 = q0, q_N = qf, v_0 = v_N = 0 as fixed variables
//   limits      (IpoptOptions::limits, the semantics of OracleOptions::limits) as variable bounds
//               at the nodes: |u_k,i| <= effort_i, |v_k,i| <= velocity_i, lower_i <= q_k,i <=
//               upper_i.
// Why trapezoidal and this form rather than Hermite-Simpson: the two integration rows make the
// nodes (q_k, v_k, a_k) exactly the knots of a C2 cubic spline q(t), so the solution IS a
// trajectory of the oracle's family (a ResidualSplineTrajectory of degree 3 on N segments with
// the same grading: the cubic prior plus a cubic B-spline residual), not an interpolation of it.
// The torque the verifier and the evaluator apply, ID along that spline, is then the
// transcription's own u between the nodes as well, so no dynamics defect is hidden between nodes,
// and the returned trajectory can warm-start the Ceres oracle. Hermite-Simpson would add a midpoint
// per interval and give a C1 trajectory (a jump in a at every node) that the spline cannot hold.
// The price: the node quadrature of the Joule term is O(h^2) accurate; the discrete optimum is
// O(h^2) from the continuous one in q, and its true energy falls about 8x per halving of h (the
// known answers in tests/ocp/ipopt_oracle_test.cc: 8.5e-7 relative for the pure inertia and
// 6.7e-6 with viscous friction at N = 100 uniform; 1.0e-7 and 8.6e-7 on the default graded
// nodes).
//
// Why graded nodes (default a = 0.5): minimum-energy motions have thin boundary layers at both
// ends (the torque changes fastest there), and the O(h^2) error is largest where they are. On
// the 16 seeded UR5e tasks of experiments/ipopt_crosscheck.cc, N = 100 uniform is up to 2.8e-3
// above the oracle (two tasks over 0.1 %); N = 200 uniform and N = 100 with a = 0.5 both agree
// to 2.6e-4 (the same worst task), at half the cost for the graded mesh; a = 0.7 gives 5.5e-4
// and a = 0.9 1.0e-3 (the middle intervals then grow too much).
//
// Hessian of the Lagrangian (IpoptOptions::hessian):
//   kLimitedMemory  IPOPT's L-BFGS approximation (hessian_approximation = limited-memory).
//   kExact          the objective's analytic Hessian (2 w r_i on u_i u_i, w on u_i v_i) plus,
//                   for the dynamics rows, central finite differences over q_k and v_k of the
//                   analytic gradient lambda_k^T [dtau/dq, dtau/dv, M] (the integration rows are
//                   linear; ID is linear in a, so the a-a block is zero and the a-(q, v) blocks
//                   come from the differenced M^T lambda_k). 4 n RNEA-derivative calls per node;
//                   "exact" up to the O(delta^2) differencing error, never a quasi-Newton model.
//
// Status (the house rule: a status tells the truth): kConverged only when IPOPT reports
// Solve_Succeeded AND the dense limits check passes (when limits are on) AND, with verification
// on, the CVODES replay passes. kInfeasible when IPOPT detects local infeasibility or IPOPT
// succeeded while the dense check finds a limit exceeded between the nodes (beyond 0.1 %);
// kNoConvergence on the iteration or time budget (also "solved to acceptable level" only);
// kVerificationFailed as for the oracle; kFailed otherwise (restoration failure, invalid
// numbers, ...).
//
// IPOPT is optional at build time (ECOTRAJ_IPOPT). Without it IpoptAvailable() is false and the
// IpoptOracle constructor throws ecotraj::Error saying so. Sequential MUMPS is not thread safe:
// do not run two solves at once in one process.
#pragma once

#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/limits.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/ocp/trajectory.h"
#include "ecotraj/ocp/verifier.h"

namespace ecotraj::ocp {

struct IpoptOptions {
  static constexpr int kMaxIntervals = 1000;
  enum class Hessian { kExact, kLimitedMemory };
  enum class Objective { kWorkIdentity, kNodePower };

  int intervals = 100;                             ///< N, in [2, kMaxIntervals]
  double grading = 0.5;                            ///< node grading in [0, 1), see above
  Hessian hessian = Hessian::kExact;               ///< see the file comment
  Objective objective = Objective::kWorkIdentity;  ///< see the file comment
  double tolerance = 1e-8;                         ///< IPOPT's tol (scaled NLP error)
  double constraint_tolerance = 1e-8;              ///< IPOPT's constr_viol_tol (absolute)
  int max_iterations = 3000;                       ///< IPOPT's max_iter
  double max_solver_time_s = 1e6;                  ///< wall time, checked every IPOPT iteration
  /// Relative step of the exact Hessian's central differences: delta = step * max(1, |x|).
  double hessian_step = 1e-5;
  int print_level = 0;  ///< IPOPT's print_level (0 = silent, 5 = IPOPT's default)
  /// IPOPT's mu_init for a solve from a warm start (a cold one keeps IPOPT's 0.1). A primal
  /// warm start near the optimum is pushed away from it by the default barrier: on the 16 UR5e
  /// tasks of the cross-check, 1e-4 takes the warm start from the oracle's optimum in 6
  /// iterations (8 with 0.1) and the one from the NN plan in a median 225 ms CPU (289; p95 0.89 s
  /// against 1.6 s).
  double warm_start_mu_init = 1e-4;
  EnergyOptions energy;
  bool verify = true;  ///< re-simulate every solution with CVODES (verifier.h)
  VerificationOptions verification;
  bool limits = true;  ///< hold the robot's joint limits (as OracleOptions::limits)
  LimitCheckOptions limit_check;

  /// False (with a message naming the field) for an out-of-range value.
  bool IsValid(std::string* error) const;
};

/// "exact", "limited-memory".
const char* ToString(IpoptOptions::Hessian hessian);

/// True when this ecotraj was built with IPOPT (ECOTRAJ_IPOPT).
bool IpoptAvailable();

/// The IPOPT version this ecotraj was built with ("3.11.9"), or "" without IPOPT.
std::string IpoptVersion();

class IpoptOracle {
 public:
  /// Throws InvalidArgument when !options.IsValid(), and ecotraj::Error when built without
  /// IPOPT.
  IpoptOracle(const dynamics::Robot& robot, const IpoptOptions& options = {});

  /// Solves from the cubic prior sampled at the nodes. Throws InvalidArgument for a task that
  /// fails CheckTask; numerical trouble is reported in the status. The solution's trajectory is
  /// the C2 cubic spline through the nodes (degree 3, `intervals` segments, `grading`);
  /// iterations are IPOPT's; initial_cost and final_cost are the transcription's objective (the
  /// trapezoid energy, J) at the start and at the end.
  OracleSolution Solve(const Task& task) const;

  /// Solves from a warm start: any trajectory of the same task, sampled at the nodes (q, v, a;
  /// u = ID(q, v, a)).
  OracleSolution Solve(const Task& task, const Trajectory& warm_start) const;

  const IpoptOptions& options() const { return options_; }
  const dynamics::Robot& robot() const { return robot_; }

 private:
  const dynamics::Robot& robot_;
  IpoptOptions options_;
};

}  // namespace ecotraj::ocp
