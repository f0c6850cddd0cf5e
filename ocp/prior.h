// The two analytic pieces the oracle and the learned planner share.
//
// Cubic prior ("standard planner"): the rest-to-rest cubic
//     p(xi) = q0 + (qf - q0) h(xi),   h(xi) = 3 xi^2 - 2 xi^3,   xi = t / tf in [0, 1],
// so p(0) = q0, p(1) = qf, p'(0) = p'(1) = 0. Time derivatives: dp/dt = p'(xi) / tf,
// d2p/dt2 = p''(xi) / tf^2.
//
// Boundary scaling: s(xi) = xi^2 (1 - xi)^2, with s(0) = s(1) = s'(0) = s'(1) = 0. A residual of
// the form s(xi) o(xi) leaves the prior's boundary conditions intact for any o.
#pragma once

#include <Eigen/Core>

namespace ecotraj::ocp {

/// Value and first two xi-derivatives of a scalar function of xi.
struct Derivatives2 {
  double value = 0.0;
  double d1 = 0.0;
  double d2 = 0.0;
};

/// h(xi) = 3 xi^2 - 2 xi^3 and its derivatives.
inline Derivatives2 CubicBlend(double xi) {
  return {xi * xi * (3.0 - 2.0 * xi), 6.0 * xi * (1.0 - xi), 6.0 - 12.0 * xi};
}

/// s(xi) = xi^2 (1 - xi)^2 and its derivatives.
inline Derivatives2 BoundaryScaling(double xi) {
  const double u = 1.0 - xi;
  return {xi * xi * u * u, 2.0 * xi * u * (1.0 - 2.0 * xi), 2.0 - 12.0 * xi + 12.0 * xi * xi};
}

/// The cubic prior of a task, in time.
class CubicPrior {
 public:
  CubicPrior(const Eigen::VectorXd& q0, const Eigen::VectorXd& qf, double tf)
      : q0_(q0), delta_(qf - q0), tf_(tf) {}

  double tf() const { return tf_; }
  int nv() const { return static_cast<int>(q0_.size()); }

  /// Position, velocity and acceleration at time t (outputs sized nv; no allocation).
  template <typename Q, typename V, typename A>
  void Evaluate(double t, Q&& q, V&& v, A&& a) const {
    const Derivatives2 h = CubicBlend(t / tf_);
    q = q0_ + h.value * delta_;
    v = (h.d1 / tf_) * delta_;
    a = (h.d2 / (tf_ * tf_)) * delta_;
  }

 private:
  Eigen::VectorXd q0_;
  Eigen::VectorXd delta_;
  double tf_;
};

}  // namespace ecotraj::ocp
