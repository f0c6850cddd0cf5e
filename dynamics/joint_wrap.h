// 2pi-equivalents of revolute joint angles: a revolute joint at q and at q + 2 pi k (integer k)
// has the same pose, and the choice among them decides how far a motion turns the joint. A
// continuous joint (limits +-infinity) admits every k; a limited one only those inside
// [lower, upper].
#pragma once

#include <Eigen/Core>

#include "ecotraj/dynamics/model.h"

namespace ecotraj::dynamics {

/// The 2pi-equivalent q + 2 pi k inside [lower, upper] nearest `reference` (infinite limits for
/// a continuous joint). Returns `q` itself when no equivalent lies inside the limits (a q outside
/// them stays outside, for the caller's limit check) or when q or the reference is not finite.
/// Of two equally near equivalents (|q - reference| an odd multiple of pi) the one with the
/// larger k is taken.
double NearestEquivalent(double q, double reference, double lower, double upper);

/// NearestEquivalent for every joint of `model`, with its position limits. `q` and `reference`
/// have model.nv() entries (Eigen asserts otherwise).
Eigen::VectorXd NearestEquivalent(const Model& model, const Eigen::VectorXd& q,
                                  const Eigen::VectorXd& reference);

}  // namespace ecotraj::dynamics
