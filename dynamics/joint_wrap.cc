#include "ecotraj/dynamics/joint_wrap.h"

#include <algorithm>
#include <cmath>

namespace ecotraj::dynamics {

double NearestEquivalent(double q, double reference, double lower, double upper) {
  if (!std::isfinite(q) || !std::isfinite(reference)) return q;
  constexpr double kTwoPi = 2.0 * M_PI;
  // The distance |q + 2 pi k - reference| is convex in k, so the nearest admissible k is the
  // unconstrained nearest one clamped to the admissible range [k_lo, k_hi].
  double k = std::floor((reference - q) / kTwoPi + 0.5);
  if (std::isfinite(lower)) k = std::max(k, std::ceil((lower - q) / kTwoPi));
  if (std::isfinite(upper)) k = std::min(k, std::floor((upper - q) / kTwoPi));
  // Rounding of the division may put q + 2 pi k a few ulps past a limit: step back inside.
  double v = q + kTwoPi * k;
  if (v > upper) v = q + kTwoPi * (k - 1.0);
  if (v < lower) v = q + kTwoPi * (k + 1.0);
  return v >= lower && v <= upper ? v : q;
}

Eigen::VectorXd NearestEquivalent(const Model& model, const Eigen::VectorXd& q,
                                  const Eigen::VectorXd& reference) {
  Eigen::VectorXd out(q.size());
  for (int i = 0; i < q.size(); ++i) {
    const JointLimits& l = model.limits[i];
    out(i) = NearestEquivalent(q(i), reference(i), l.lower, l.upper);
  }
  return out;
}

}  // namespace ecotraj::dynamics
