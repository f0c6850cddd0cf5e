// The direct-collocation NLP of ipopt_oracle.h as plain arrays, with no IPOPT type: sizes,
// bounds, objective, constraints, their analytic Jacobian (triplets) and the Hessian of the
// Lagrangian (analytic objective part, differenced constraint part). The IPOPT adapter
// (with_ipopt.cc) only forwards to it; the tests check it directly (numeric twins).
//
// Layout: node k (0..N) holds 4 n variables, x[4 n k + (0, n, 2 n, 3 n) + i] = q_i, v_i, a_i,
// u_i. Constraints: first the dynamics rows, n per node (row n k + i: u_i - ID_i), then per
// interval k (0..N-1) n velocity rows and n position rows (row n (N + 1) + 2 n k + i and
// + n + i), the formulas of ipopt_oracle.h.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/model.h"
#include "ecotraj/ocp/limits.h"
#include "ecotraj/ocp/residual_spline.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::ocp::ipopt_detail {

/// IPOPT's infinite bound (nlp_upper_bound_inf is 1e19).
inline constexpr double kInfiniteBound = 2e19;

class Transcription {
 public:
  /// `task` must pass CheckTask; intervals >= 2. limits: hold the model's joint limits as
  /// variable bounds. hessian_step: relative step of the differenced constraint Hessian.
  /// work_identity: the objective's mechanical part by the work identity (IpoptOptions).
  /// grading in [0, 1): the nodes are t_k = tf b_k, b_k the breakpoints of BSplineBasis(3,
  /// intervals, grading) (0: uniform).
  Transcription(const dynamics::Model& model, const Task& task, int intervals, bool limits,
                double hessian_step, bool work_identity = true, double grading = 0.0);

  int nv() const { return n_; }
  int intervals() const { return intervals_; }
  double grading() const { return grading_; }
  /// Width of interval k (0..N-1), t_{k+1} - t_k.
  double h(int k) const { return h_[k]; }
  /// Node time t_k (k = 0..N; t_N = tf exactly).
  double t(int k) const { return t_[k]; }
  int num_variables() const { return 4 * n_ * (intervals_ + 1); }
  int num_constraints() const { return n_ * (intervals_ + 1) + 2 * n_ * intervals_; }
  int Q(int k, int i) const { return 4 * n_ * k + i; }
  int V(int k, int i) const { return 4 * n_ * k + n_ + i; }
  int A(int k, int i) const { return 4 * n_ * k + 2 * n_ + i; }
  int U(int k, int i) const { return 4 * n_ * k + 3 * n_ + i; }
  /// Trapezoid weight of node k: half of each adjacent interval.
  double Weight(int k) const {
    return 0.5 * ((k > 0 ? h_[k - 1] : 0.0) + (k < intervals_ ? h_[k] : 0.0));
  }

  /// Simpson weight of node k (h / 6 per adjacent interval).
  double SimpsonNodeWeight(int k) const { return Weight(k) / 3.0; }
  /// v(t_k + h_k / 2) of the cubic on interval k, from its end values.
  double MidVelocity(int k, double v0, double v1, double a0, double a1) const {
    return 0.5 * (v0 + v1) + h_[k] * (a0 - a1) / 8.0;
  }

  void Bounds(double* x_lower, double* x_upper, double* g_lower, double* g_upper) const;

  /// Tightens joint `joint`'s bound of `kind` at the nodes by `margin`: a torque or velocity
  /// bound becomes (1 - margin) times the limit (margin relative, accumulated multiplicatively),
  /// a position bound moves inwards by `margin` rad (accumulated). For limits exceeded between
  /// the nodes (the dense check); the dense check itself always uses the true limits.
  void TightenLimit(int joint, LimitKind kind, double margin);

  /// f(x) (J); false when it is not finite.
  bool Objective(const double* x, double* f) const;
  void Gradient(const double* x, double* grad) const;
  /// g(x); false when a value is not finite.
  bool Constraints(const double* x, double* g);

  /// Sparsity of the constraint Jacobian (row, column), fixed.
  const std::vector<int>& jacobian_rows() const { return jac_rows_; }
  const std::vector<int>& jacobian_cols() const { return jac_cols_; }
  bool JacobianValues(const double* x, double* values);

  /// Sparsity of the lower triangle (row >= column) of the Hessian of the Lagrangian.
  const std::vector<int>& hessian_rows() const { return hess_rows_; }
  const std::vector<int>& hessian_cols() const { return hess_cols_; }
  /// sigma * hess f + sum_c lambda_c hess g_c (see ipopt_oracle.h for the constraint part).
  bool HessianValues(const double* x, double sigma, const double* lambda, double* values);

  /// A starting point from any trajectory of the task: q, v, a sampled at the nodes (the
  /// boundary values forced to the task's), u = ID(q, v, a).
  std::vector<double> Sample(const Trajectory& trajectory);

  /// The C2 cubic spline through the nodes' q_k (degree 3, N segments, the transcription's
  /// grading): the solution as
  /// a trajectory of the oracle's family. Exactly the transcription's trajectory when the
  /// integration rows hold.
  std::shared_ptr<ResidualSplineTrajectory> ToTrajectory(const double* x) const;

 private:
  const dynamics::Model& model_;
  Task task_;
  int n_;
  int intervals_;
  double grading_;
  std::vector<double> t_, h_;
  bool limits_;
  std::vector<double> effort_scale_, velocity_scale_, position_margin_;  ///< TightenLimit
  double hessian_step_;
  bool work_identity_;
  dynamics::Data data_;
  double delta_potential_ = 0.0;  ///< V(qf) - V(q0)
  std::vector<int> jac_rows_, jac_cols_;
  std::vector<double> jac_linear_;  ///< the constant values of the integration rows
  std::vector<int> hess_rows_, hess_cols_;
  Eigen::VectorXd q_, v_, a_;
  Eigen::MatrixXd grad_plus_, grad_minus_, g_fd_;
};

}  // namespace ecotraj::ocp::ipopt_detail
