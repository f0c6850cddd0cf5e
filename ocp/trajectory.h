// A joint trajectory q(t) on [0, tf] with its first two time derivatives: the common currency of
// the oracle, the energy evaluator, the verifier and the learned planner.
#pragma once

#include <Eigen/Core>
#include <cassert>
#include <vector>

namespace ecotraj::ocp {

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual int nv() const = 0;
  virtual double tf() const = 0;
  /// q (rad), v = dq/dt (rad/s), a = d2q/dt2 (rad/s^2) at t in [0, tf]. Outputs have nv entries.
  /// Implementations allocate nothing and do not throw.
  virtual void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                        Eigen::Ref<Eigen::VectorXd> a) const = 0;
  /// The same at `count` times t[0], ..., t[count - 1]: column g of q, v and a (nv x count or
  /// wider) at t[g]. The default calls Evaluate at each time; a trajectory that is cheaper to
  /// evaluate in batches (a learned planner's candidate: one matrix product for all times)
  /// overrides it. Same contract as Evaluate: no allocation, no throw.
  virtual void EvaluateMany(const double* t, int count, Eigen::Ref<Eigen::MatrixXd> q,
                            Eigen::Ref<Eigen::MatrixXd> v, Eigen::Ref<Eigen::MatrixXd> a) const {
    for (int g = 0; g < count; ++g) Evaluate(t[g], q.col(g), v.col(g), a.col(g));
  }
  /// The positions alone at t[0..count) into column g of q (nv x count or wider): the same q as
  /// EvaluateMany's. The default evaluates all three at each time (nv <= kMaxPositionsNv); a
  /// trajectory whose positions cost less than its derivatives (a learned candidate) overrides
  /// it. Same contract: no allocation, no throw.
  static constexpr int kMaxPositionsNv = 64;
  virtual void EvaluatePositions(const double* t, int count, Eigen::Ref<Eigen::MatrixXd> q) const {
    const int n = nv();
    assert(n <= kMaxPositionsNv);
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxPositionsNv, 1> v(n), a(n);
    for (int g = 0; g < count; ++g) Evaluate(t[g], q.col(g), v, a);
  }
  /// Increasing times 0 = t_0 < ... < t_m = tf between which the trajectory is smooth (a
  /// spline's breakpoints); quadratures align their intervals with them.
  virtual std::vector<double> Breakpoints() const { return {0.0, tf()}; }
};

}  // namespace ecotraj::ocp
