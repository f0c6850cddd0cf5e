#include "ecotraj/dynamics/model.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>

namespace ecotraj::dynamics {

void BodyInertia::Merge(const BodyInertia& other, const Eigen::Isometry3d& pose) {
  const double m = mass + other.mass;
  if (m <= 0.0) return;
  const Eigen::Vector3d c_other = pose * other.com;
  const Eigen::Vector3d c = (mass * com + other.mass * c_other) / m;
  auto shift = [](double mass_, const Eigen::Vector3d& d) {
    return mass_ * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  };
  const Eigen::Matrix3d r = pose.linear();
  inertia = inertia + shift(mass, com - c) + r * other.inertia * r.transpose() +
            shift(other.mass, c_other - c);
  com = c;
  mass = m;
}

bool Model::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  const size_t n = joint_names.size();
  if (n == 0) return fail("the model has no movable joint");
  if (joint_placement.size() != n || joint_axis.size() != n || bodies.size() != n ||
      limits.size() != n || actuators.size() != n) {
    return fail("model arrays have inconsistent sizes");
  }
  if (!gravity.allFinite()) return fail("gravity is not finite");
  for (size_t i = 0; i < n; ++i) {
    const std::string& j = joint_names[i];
    if (!joint_placement[i].matrix().allFinite())
      return fail("joint '" + j + "': placement not finite");
    if (!joint_axis[i].allFinite() || std::abs(joint_axis[i].norm() - 1.0) > 1e-9) {
      return fail("joint '" + j + "': axis is not a unit vector");
    }
    const BodyInertia& b = bodies[i];
    if (!std::isfinite(b.mass) || b.mass < 0.0) return fail("joint '" + j + "': negative mass");
    if (!b.com.allFinite() || !b.inertia.allFinite())
      return fail("joint '" + j + "': inertia not finite");
    if ((b.inertia - b.inertia.transpose()).cwiseAbs().maxCoeff() > 1e-12) {
      return fail("joint '" + j + "': inertia tensor is not symmetric");
    }
    const double min_eig =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(b.inertia).eigenvalues()(0);
    if (min_eig < -1e-12)
      return fail("joint '" + j + "': inertia tensor is not positive semidefinite");
    const JointLimits& l = limits[i];
    if (std::isnan(l.lower) || std::isnan(l.upper) || l.lower > l.upper) {
      return fail("joint '" + j + "': lower limit is above upper limit");
    }
    if (!(std::isfinite(l.effort) && l.effort >= 0.0)) {
      return fail("joint '" + j + "': effort limit must be finite and >= 0 (0 = none)");
    }
    if (!(std::isfinite(l.velocity) && l.velocity >= 0.0)) {
      return fail("joint '" + j + "': velocity limit must be finite and >= 0 (0 = none)");
    }
    std::string why;
    if (!actuators[i].IsValid(&why)) return fail("joint '" + j + "': actuator " + why);
  }
  return true;
}

int Model::JointIndex(const std::string& joint_name) const {
  for (size_t i = 0; i < joint_names.size(); ++i) {
    if (joint_names[i] == joint_name) return static_cast<int>(i);
  }
  return -1;
}

Eigen::VectorXd Model::JouleCoefficients() const {
  Eigen::VectorXd r(nv());
  for (int i = 0; i < nv(); ++i) r(i) = actuators[i].r;
  return r;
}

}  // namespace ecotraj::dynamics
