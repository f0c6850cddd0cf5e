// Template definitions of dynamics/actuator.h (small; included by it).
#pragma once

#include <cmath>

namespace ecotraj::dynamics {

template <typename T>
T Actuator::FrictionTorque(const T& v) const {
  using std::tanh;
  T tau = T(viscous_friction) * v;
  if (coulomb_friction != 0.0) tau += T(coulomb_friction) * tanh(v / T(coulomb_smoothing));
  return tau;
}

}  // namespace ecotraj::dynamics
