// The oracle's trajectory parameterisation: cubic prior + boundary-preserving B-spline residual,
//     q(t) = p(t) + r(xi),   r(xi) = sum_j c_j N_j(xi),   xi = t / tf,
// with N_j the clamped B-spline basis of bspline.h (uniform or end-graded knots) and the
// coefficient columns c_0 = c_1 = c_{K-2} = c_{K-1} = 0, so q(0) = q0, q(tf) = qf, v(0) = v(tf) = 0
// for any free coefficients c_2..c_{K-3} (K - 4 free columns of n values each). Resolution =
// (degree, segments, knot grading); zero coefficients give the prior itself.
#pragma once

#include <Eigen/Core>

#include "ecotraj/ocp/bspline.h"
#include "ecotraj/ocp/prior.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::ocp {

class ResidualSplineTrajectory : public Trajectory {
 public:
  /// Requires segments + degree >= 5 (at least one free coefficient column); knot grading as in
  /// bspline.h.
  ResidualSplineTrajectory(const Task& task, int degree, int segments, double grading = 0.0);

  int nv() const override { return static_cast<int>(task_.q0.size()); }
  double tf() const override { return task_.tf; }
  void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                Eigen::Ref<Eigen::VectorXd> a) const override;
  std::vector<double> Breakpoints() const override;

  /// The residual r(xi) = q - p and its xi-derivatives (outputs sized nv).
  void EvaluateResidual(double xi, Eigen::Ref<Eigen::VectorXd> r, Eigen::Ref<Eigen::VectorXd> dr,
                        Eigen::Ref<Eigen::VectorXd> ddr) const;

  const Task& task() const { return task_; }
  const CubicPrior& prior() const { return prior_; }
  const BSplineBasis& basis() const { return basis_; }
  int num_free() const { return basis_.num_basis() - 4; }

  /// n x K coefficient matrix; columns 0, 1, K-2, K-1 must stay zero.
  const Eigen::MatrixXd& coefficients() const { return coefficients_; }
  /// Sets the free columns 2..K-3 from an n x (K-4) matrix.
  void SetFreeCoefficients(const Eigen::MatrixXd& free);
  /// The free columns as an n x (K-4) matrix.
  Eigen::MatrixXd FreeCoefficients() const { return coefficients_.middleCols(2, num_free()); }

  /// Least-squares fit of the free coefficients to another trajectory's residual q - p, sampled
  /// at `samples_per_segment` points per segment (a warm start from any trajectory; its
  /// positions alone, Trajectory::EvaluatePositions, in one batch).
  void FitTo(const Trajectory& other, int samples_per_segment = 8);

 private:
  Task task_;
  CubicPrior prior_;
  BSplineBasis basis_;
  Eigen::MatrixXd coefficients_;
};

}  // namespace ecotraj::ocp
