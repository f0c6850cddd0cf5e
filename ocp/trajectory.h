// A joint trajectory q(t) on [0, tf] with its first two time derivatives: the common currency of
// the oracle, the energy evaluator, the verifier and the learned planner.
#pragma once

#include <Eigen/Core>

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
  /// The trajectory is smooth on each of this many equal sub-intervals of [0, tf] (a spline's
  /// segments); quadratures align their intervals with them.
  virtual int smooth_pieces() const { return 1; }
};

}  // namespace ecotraj::ocp
