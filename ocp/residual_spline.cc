#include "ecotraj/ocp/residual_spline.h"

#include <Eigen/QR>
#include <cassert>
#include <vector>

namespace ecotraj::ocp {

ResidualSplineTrajectory::ResidualSplineTrajectory(const Task& task, int degree, int segments,
                                                   double grading)
    : task_(task),
      prior_(task.q0, task.qf, task.tf),
      basis_(degree, segments, grading),
      coefficients_(Eigen::MatrixXd::Zero(task.q0.size(), segments + degree)) {
  assert(segments + degree >= 5);
}

void ResidualSplineTrajectory::EvaluateResidual(double xi, Eigen::Ref<Eigen::VectorXd> r,
                                                Eigen::Ref<Eigen::VectorXd> dr,
                                                Eigen::Ref<Eigen::VectorXd> ddr) const {
  double n0[BSplineBasis::kMaxDegree + 1], n1[BSplineBasis::kMaxDegree + 1],
      n2[BSplineBasis::kMaxDegree + 1];
  const int first = basis_.Evaluate(xi, n0, n1, n2);
  r.setZero();
  dr.setZero();
  ddr.setZero();
  for (int k = 0; k <= basis_.degree(); ++k) {
    const auto c = coefficients_.col(first + k);
    r += n0[k] * c;
    dr += n1[k] * c;
    ddr += n2[k] * c;
  }
}

void ResidualSplineTrajectory::Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q,
                                        Eigen::Ref<Eigen::VectorXd> v,
                                        Eigen::Ref<Eigen::VectorXd> a) const {
  const double tf = task_.tf;
  const double xi = t / tf;
  prior_.Evaluate(t, q, v, a);
  double n0[BSplineBasis::kMaxDegree + 1], n1[BSplineBasis::kMaxDegree + 1],
      n2[BSplineBasis::kMaxDegree + 1];
  const int first = basis_.Evaluate(xi, n0, n1, n2);
  const double inv_tf = 1.0 / tf;
  for (int k = 0; k <= basis_.degree(); ++k) {
    const auto c = coefficients_.col(first + k);
    q += n0[k] * c;
    v += (n1[k] * inv_tf) * c;
    a += (n2[k] * inv_tf * inv_tf) * c;
  }
}

std::vector<double> ResidualSplineTrajectory::Breakpoints() const {
  std::vector<double> out(basis_.segments() + 1);
  for (int s = 0; s <= basis_.segments(); ++s) out[s] = basis_.Breakpoint(s) * task_.tf;
  out.back() = task_.tf;
  return out;
}

void ResidualSplineTrajectory::SetFreeCoefficients(const Eigen::MatrixXd& free) {
  assert(free.rows() == coefficients_.rows() && free.cols() == num_free());
  coefficients_.middleCols(2, num_free()) = free;
}

void ResidualSplineTrajectory::FitTo(const Trajectory& other, int samples_per_segment) {
  const int n = nv();
  const int samples = basis_.segments() * samples_per_segment;
  Eigen::MatrixXd design = Eigen::MatrixXd::Zero(samples, num_free());
  Eigen::MatrixXd target(samples, n);
  Eigen::VectorXd p(n), pv(n), pa(n);
  std::vector<double> xi(samples), t(samples);
  for (int s = 0; s < samples; ++s) {
    const int piece = s / samples_per_segment;
    const double lo = basis_.Breakpoint(piece), hi = basis_.Breakpoint(piece + 1);
    xi[s] = lo + (hi - lo) * ((s % samples_per_segment) + 0.5) / samples_per_segment;
    t[s] = xi[s] * tf();
  }
  // All samples of `other` at once (a learned candidate evaluates them as one batch).
  Eigen::MatrixXd q(n, samples);
  other.EvaluatePositions(t.data(), samples, q);
  double n0[BSplineBasis::kMaxDegree + 1];
  for (int s = 0; s < samples; ++s) {
    const int first = basis_.Evaluate(xi[s], n0, nullptr, nullptr);
    for (int k = 0; k <= basis_.degree(); ++k) {
      const int j = first + k - 2;
      if (j >= 0 && j < num_free()) design(s, j) = n0[k];
    }
    prior_.Evaluate(t[s], p, pv, pa);
    target.row(s) = (q.col(s) - p).transpose();
  }
  const Eigen::MatrixXd free = design.colPivHouseholderQr().solve(target).transpose();
  SetFreeCoefficients(free);
}

}  // namespace ecotraj::ocp
