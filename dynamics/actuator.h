// Actuator and friction model of one joint, and the electrical power of a motion.
//
// The DC-motor equivalent circuit gives, for joint torque u_i (N m) and joint velocity v_i (rad/s),
//     P_i = r_i u_i^2 + v_i u_i          (W; Joule losses + mechanical power, P_i < 0 regenerates)
// with r_i = R_a / (k_t N)^2, R_a the armature resistance (ohm), k_t the motor torque constant
// (N m / A) and N the gear ratio, or r_i given directly (W / (N m)^2).
//
// Friction torque, added to the rigid-body torque by inverse dynamics:
//     tau_friction_i = f_v v_i + f_c tanh(v_i / eps)
// with f_v viscous (N m s / rad), f_c Coulomb (N m) and eps the smoothing width (rad / s).
// A rotor inertia J_m (kg m^2, motor side) adds J_m N^2 to the joint's diagonal inertia.
#pragma once

#include <string>

namespace ecotraj::dynamics {

struct Actuator {
  double r = 0.0;                  ///< Joule coefficient, W / (N m)^2
  double viscous_friction = 0.0;   ///< f_v, N m s / rad
  double coulomb_friction = 0.0;   ///< f_c, N m
  double coulomb_smoothing = 0.0;  ///< eps, rad / s; > 0 whenever f_c > 0
  double reflected_inertia = 0.0;  ///< J_m N^2, kg m^2, joint side

  /// Checks the values: all finite and >= 0, eps > 0 when f_c > 0.
  bool IsValid(std::string* error) const;

  /// f_v v + f_c tanh(v / eps).
  template <typename T>
  T FrictionTorque(const T& v) const;
  /// d(FrictionTorque)/dv.
  double FrictionTorqueDerivative(double v) const;
};

/// Builds r from motor data: R_a / (k_t N)^2. Arguments must be > 0 (R_a may be 0).
double JouleCoefficient(double armature_resistance_ohm, double torque_constant_nm_per_a,
                        double gear_ratio);

}  // namespace ecotraj::dynamics

#include "ecotraj/dynamics/actuator_impl.h"
