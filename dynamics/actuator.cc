#include "ecotraj/dynamics/actuator.h"

#include <cmath>
#include <sstream>

namespace ecotraj::dynamics {

bool Actuator::IsValid(std::string* error) const {
  auto bad = [&](const char* what, double value, const char* rule) {
    if (error) {
      std::ostringstream os;
      os << what << " = " << value << " " << rule;
      *error = os.str();
    }
    return false;
  };
  const struct {
    const char* name;
    double value;
  } fields[] = {{"r", r},
                {"viscous_friction", viscous_friction},
                {"coulomb_friction", coulomb_friction},
                {"coulomb_smoothing", coulomb_smoothing},
                {"reflected_inertia", reflected_inertia}};
  for (const auto& f : fields) {
    if (!std::isfinite(f.value)) return bad(f.name, f.value, "is not finite");
    if (f.value < 0.0) return bad(f.name, f.value, "is negative");
  }
  if (coulomb_friction > 0.0 && coulomb_smoothing <= 0.0) {
    return bad("coulomb_smoothing", coulomb_smoothing, "must be > 0 when coulomb_friction > 0");
  }
  return true;
}

double Actuator::FrictionTorqueDerivative(double v) const {
  double d = viscous_friction;
  if (coulomb_friction != 0.0) {
    const double th = std::tanh(v / coulomb_smoothing);
    d += coulomb_friction * (1.0 - th * th) / coulomb_smoothing;
  }
  return d;
}

double JouleCoefficient(double armature_resistance_ohm, double torque_constant_nm_per_a,
                        double gear_ratio) {
  const double kn = torque_constant_nm_per_a * gear_ratio;
  return armature_resistance_ohm / (kn * kn);
}

}  // namespace ecotraj::dynamics
