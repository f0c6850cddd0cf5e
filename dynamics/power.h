// Electrical power of the DC-motor model (see actuator.h):
//     P = sum_i r_i u_i^2 + v_i u_i = joule + mechanical   (W)
// u: joint torques (N m), v: joint velocities (rad / s). P < 0 is power regenerated.
#pragma once

#include <Eigen/Core>

#include "ecotraj/dynamics/model.h"

namespace ecotraj::dynamics {

template <typename T>
struct PowerTpl {
  T joule;       ///< sum r_i u_i^2 >= 0
  T mechanical;  ///< sum v_i u_i
  T total() const { return joule + mechanical; }
};
using Power = PowerTpl<double>;

template <typename T, typename DerivedV, typename DerivedU>
PowerTpl<T> ElectricalPower(const Model& model, const Eigen::MatrixBase<DerivedV>& v,
                            const Eigen::MatrixBase<DerivedU>& u) {
  PowerTpl<T> p{T(0), T(0)};
  for (int i = 0; i < model.nv(); ++i) {
    p.joule += T(model.actuators[i].r) * u(i) * u(i);
    p.mechanical += v(i) * u(i);
  }
  return p;
}

}  // namespace ecotraj::dynamics
