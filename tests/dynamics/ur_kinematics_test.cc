#include "ecotraj/dynamics/ur_kinematics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

namespace ecotraj::dynamics {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr double kPi = 3.14159265358979323846;

double TranslationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

double RotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.linear() - b.linear()).cwiseAbs().maxCoeff();
}

// Largest |a_i - b_i| with each difference taken modulo 2 pi.
double MaxAngleDiff(const Vector6d& a, const Vector6d& b) {
  double m = 0.0;
  for (int i = 0; i < 6; ++i) m = std::max(m, std::abs(std::remainder(a[i] - b[i], 2.0 * kPi)));
  return m;
}

// Every angle in (-pi, pi].
bool IsWrapped(const Vector6d& q) {
  for (int i = 0; i < 6; ++i) {
    if (!(q[i] > -kPi && q[i] <= kPi)) return false;
  }
  return true;
}

std::string ToString(const Vector6d& q) {
  std::ostringstream os;
  os.precision(17);
  os << "(" << q[0];
  for (int i = 1; i < 6; ++i) os << ", " << q[i];
  os << ")";
  return os.str();
}

// Solves `target` on every branch, none of which may refuse it as invalid input, and calls
// check(branch, sol) for each solution found, which must be wrapped into (-pi, pi]; adds the
// number of solutions to *solutions.
template <typename Check>
void ForEachIkSolution(const UrGeometry& g, const Eigen::Isometry3d& target, int* solutions,
                       Check&& check) {
  for (const UrIkBranch& branch : UrIkBranch::All()) {
    SCOPED_TRACE("branch=" + branch.Name());
    Vector6d sol;
    const UrIkStatus status = UrInverseKinematics(g, target, branch, &sol);
    ASSERT_NE(status, UrIkStatus::kInvalidInput);
    if (status != UrIkStatus::kOk) continue;
    ++*solutions;
    EXPECT_TRUE(IsWrapped(sol)) << ToString(sol);
    check(branch, sol);
  }
}

TEST(UrKinematicsTest, RandomPosesRoundTrip) {
  constexpr unsigned kSeed = 20240611u;
  constexpr int kSamples = 5000;
  SCOPED_TRACE("seed=" + std::to_string(kSeed));
  const UrGeometry g = UrGeometry::Ur5e();
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> angle(-kPi, kPi);

  double max_translation_error = 0.0;
  double max_rotation_error = 0.0;
  double max_self_error = 0.0;
  int total_solutions = 0;
  for (int n = 0; n < kSamples; ++n) {
    Vector6d q;
    for (int i = 0; i < 6; ++i) q[i] = angle(rng);
    SCOPED_TRACE("sample=" + std::to_string(n) + " q=" + ToString(q));
    const Eigen::Isometry3d target = UrForwardKinematics(g, q);

    // q's own branch, from the sign conventions of UrIkBranch: the wrist centre lies on the
    // negative x1 side for the left shoulder, elbow_up <=> theta3 > 0, flip <=> theta5 < 0.
    const Eigen::Vector3d p05 = target.translation() - g.d6 * target.linear().col(2);
    UrIkBranch own;
    own.shoulder_left = std::cos(q[0]) * p05.x() + std::sin(q[0]) * p05.y() < 0.0;
    own.elbow_up = q[2] > 0.0;
    own.wrist_flip = q[4] < 0.0;

    int matches = 0;
    const auto check = [&](const UrIkBranch& branch, const Vector6d& sol) {
      if (std::abs(std::sin(sol[2])) > 1e-9) {
        EXPECT_EQ(sol[2] > 0.0, branch.elbow_up);
      }
      if (std::abs(std::sin(sol[4])) > 1e-9) {
        EXPECT_EQ(sol[4] < 0.0, branch.wrist_flip);
      }

      const Eigen::Isometry3d fk = UrForwardKinematics(g, sol);
      const double te = TranslationError(fk, target);
      const double re = RotationError(fk, target);
      max_translation_error = std::max(max_translation_error, te);
      max_rotation_error = std::max(max_rotation_error, re);
      EXPECT_LT(te, 1e-9) << "solution " << ToString(sol);
      EXPECT_LT(re, 1e-9) << "solution " << ToString(sol);

      const double self = MaxAngleDiff(sol, q);
      if (self < 1e-7) {
        ++matches;
        max_self_error = std::max(max_self_error, self);
        EXPECT_EQ(branch.Name(), own.Name());
      }
    };
    ForEachIkSolution(g, target, &total_solutions, check);
    EXPECT_EQ(matches, 1) << "own branch " << own.Name();
  }

  const double average = static_cast<double>(total_solutions) / kSamples;
  std::cout << "[ ur_kinematics ] seed=" << kSeed << " poses=" << kSamples
            << " avg_branches=" << average << " max_translation_err=" << max_translation_error
            << " max_rotation_err=" << max_rotation_error
            << " max_self_angle_err=" << max_self_error << std::endl;
  EXPECT_GT(average, 4.0);
}

TEST(UrKinematicsTest, UnreachableAndInvalidTargets) {
  const UrGeometry g = UrGeometry::Ur5e();
  const Vector6d sentinel = Vector6d::Constant(42.0);

  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 3.0, 0.0, 0.0;
  // On the base axis: the wrist centre is closer than d4 to z0.
  Eigen::Isometry3d on_axis = Eigen::Isometry3d::Identity();
  on_axis.translation() << 0.0, 0.0, 0.5;
  for (const UrIkBranch& branch : UrIkBranch::All()) {
    SCOPED_TRACE(branch.Name());
    Vector6d q = sentinel;
    EXPECT_EQ(UrInverseKinematics(g, far, branch, &q), UrIkStatus::kUnreachable);
    EXPECT_EQ(UrInverseKinematics(g, on_axis, branch, &q), UrIkStatus::kUnreachable);
    EXPECT_EQ(q, sentinel);
  }

  const Eigen::Isometry3d reachable = UrForwardKinematics(g, Vector6d::Constant(0.3));
  const UrIkBranch branch = UrIkBranch::All()[0];
  Vector6d q = sentinel;

  Eigen::Isometry3d nan_target = reachable;
  nan_target.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(UrInverseKinematics(g, nan_target, branch, &q), UrIkStatus::kInvalidInput);

  Eigen::Isometry3d inf_target = reachable;
  inf_target.linear()(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(UrInverseKinematics(g, inf_target, branch, &q), UrIkStatus::kInvalidInput);

  Eigen::Isometry3d scaled = reachable;
  scaled.linear() *= 1.01;
  EXPECT_EQ(UrInverseKinematics(g, scaled, branch, &q), UrIkStatus::kInvalidInput);

  Eigen::Isometry3d sheared = reachable;
  sheared.linear()(0, 1) += 1e-6;
  EXPECT_EQ(UrInverseKinematics(g, sheared, branch, &q), UrIkStatus::kInvalidInput);

  Eigen::Isometry3d mirrored = reachable;
  mirrored.linear().col(0) *= -1.0;
  EXPECT_EQ(UrInverseKinematics(g, mirrored, branch, &q), UrIkStatus::kInvalidInput);

  EXPECT_EQ(q, sentinel);
  EXPECT_EQ(UrInverseKinematics(g, reachable, branch, nullptr), UrIkStatus::kInvalidInput);
}

TEST(UrKinematicsTest, BranchNames) {
  const auto all = UrIkBranch::All();
  for (size_t i = 0; i < all.size(); ++i) {
    const std::string name = all[i].Name();
    SCOPED_TRACE(name);
    const auto parsed = UrIkBranch::Parse(name);
    ASSERT_TRUE(parsed.has_value());
    EXPECT_EQ(parsed->shoulder_left, all[i].shoulder_left);
    EXPECT_EQ(parsed->elbow_up, all[i].elbow_up);
    EXPECT_EQ(parsed->wrist_flip, all[i].wrist_flip);
    for (size_t j = 0; j < i; ++j) EXPECT_NE(all[j].Name(), name);
  }

  const auto classic = UrIkBranch::Parse("righty-below-noflip");
  ASSERT_TRUE(classic.has_value());
  EXPECT_FALSE(classic->shoulder_left);
  EXPECT_FALSE(classic->elbow_up);
  EXPECT_FALSE(classic->wrist_flip);
  EXPECT_EQ(classic->Name(), "right-down-noflip");

  const auto mixed = UrIkBranch::Parse("LEFTY_Above_Flip");
  ASSERT_TRUE(mixed.has_value());
  EXPECT_EQ(mixed->Name(), "left-up-flip");

  for (const char* bad : {"sideways", "", "left-up", "left-up-flip-extra", "left--up-flip",
                          "up-left-flip", "left-up-flip-", "-left-up-flip", "left up flip"}) {
    EXPECT_FALSE(UrIkBranch::Parse(bad).has_value()) << '"' << bad << '"';
  }
}

TEST(UrKinematicsTest, KnownPoses) {
  const UrGeometry g = UrGeometry::Ur5e();
  EXPECT_EQ(g.d1, 0.1625);
  EXPECT_EQ(g.a2, -0.425);
  EXPECT_EQ(g.a3, -0.3922);
  EXPECT_EQ(g.d4, 0.1333);
  EXPECT_EQ(g.d5, 0.0997);
  EXPECT_EQ(g.d6, 0.0996);

  // q = 0: p = (a2 + a3, -(d4 + d6), d1 - d5), x6 = x0, y6 = -z0, z6 = -y0.
  const Eigen::Isometry3d home = UrForwardKinematics(g, Vector6d::Zero());
  EXPECT_NEAR(home.translation().x(), -0.8172, 1e-12);
  EXPECT_NEAR(home.translation().y(), -0.2329, 1e-12);
  EXPECT_NEAR(home.translation().z(), 0.0628, 1e-12);
  Eigen::Matrix3d home_rotation;
  home_rotation << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  EXPECT_LT((home.linear() - home_rotation).cwiseAbs().maxCoeff(), 1e-12);

  // q = (0, -pi/2, 0, -pi/2, 0, 0), arm upright: p = (0, -(d4 + d6), d1 - a2 - a3 + d5),
  // x6 = -x0, y6 = -z0, z6 = -y0.
  Vector6d upright_q;
  upright_q << 0.0, -kPi / 2, 0.0, -kPi / 2, 0.0, 0.0;
  const Eigen::Isometry3d upright = UrForwardKinematics(g, upright_q);
  EXPECT_NEAR(upright.translation().x(), 0.0, 1e-12);
  EXPECT_NEAR(upright.translation().y(), -0.2329, 1e-12);
  EXPECT_NEAR(upright.translation().z(), 1.0794, 1e-12);
  Eigen::Matrix3d upright_rotation;
  upright_rotation << -1, 0, 0, 0, 0, -1, 0, -1, 0;
  EXPECT_LT((upright.linear() - upright_rotation).cwiseAbs().maxCoeff(), 1e-12);

  // Both poses are wrist singularities (theta5 = 0) with a stretched elbow (theta3 = 0); upright
  // is also a shoulder singularity (wrist centre at distance d4 from z0), so both shoulder signs
  // coincide there. Every left-shoulder branch of home returns q = 0 with theta6 = 0.
  const Eigen::Isometry3d* targets[2] = {&home, &upright};
  for (const Eigen::Isometry3d* target : targets) {
    for (const UrIkBranch& branch : UrIkBranch::All()) {
      SCOPED_TRACE(std::string(target == &home ? "home " : "upright ") + branch.Name());
      Vector6d q;
      const UrIkStatus status = UrInverseKinematics(g, *target, branch, &q);
      if (branch.shoulder_left || target == &upright) {
        ASSERT_EQ(status, UrIkStatus::kOk);
      }
      if (status != UrIkStatus::kOk) continue;
      const Eigen::Isometry3d fk = UrForwardKinematics(g, q);
      EXPECT_LT(TranslationError(fk, *target), 1e-10);
      EXPECT_LT(RotationError(fk, *target), 1e-10);
      EXPECT_EQ(q[5], 0.0);
      if (target == &home && branch.shoulder_left) {
        EXPECT_LT(MaxAngleDiff(q, Vector6d::Zero()), 1e-6) << ToString(q);
      }
      if (target == &upright) {
        EXPECT_LT(std::abs(q[0]), 1e-6) << ToString(q);
      }
    }
  }
}

UrGeometry Ur10e() {
  UrGeometry g;
  g.d1 = 0.1807;
  g.a2 = -0.6127;
  g.a3 = -0.57155;
  g.d4 = 0.17415;
  g.d5 = 0.11985;
  g.d6 = 0.11655;
  return g;
}

TEST(UrKinematicsTest, NearSingularPoses) {
  // Wrist (theta5 ~ 0, pi), elbow (theta3 ~ 0, pi) and shoulder (wrist centre at distance d4 from
  // z0) singularities, for UR5e and UR10e: every returned solution must reproduce the pose.
  // At (near) wrist singularities theta6 is fixed or ill-conditioned, which moves joint 4 along
  // its self-motion circle; combined with a nearly stretched/folded elbow the branch can then
  // become unreachable, so existence is only required away from those cases.
  constexpr unsigned kSeed = 7u;
  SCOPED_TRACE("seed=" + std::to_string(kSeed));
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double specials[] = {0.0, 1e-14, -1e-14, 1e-10, -1e-10, 1e-6, -1e-6, kPi, kPi - 1e-10};
  double max_error = 0.0;
  int shoulder_singular = 0;
  for (const UrGeometry& g : {UrGeometry::Ur5e(), Ur10e()}) {
    for (int n = 0; n < 720; ++n) {
      Vector6d q;
      for (int i = 0; i < 6; ++i) q[i] = angle(rng);
      q[4] = specials[n % 9];
      if (n % 2 == 0) q[2] = specials[(n / 9) % 9];
      if (n % 4 == 1) {
        // Put the wrist centre on the plane x1 = 0: a2 c2 + a3 c23 + d5 s234 = 0.
        q[1] = -kPi / 2 + 0.1 * unit(rng);
        q[2] = 0.1 * unit(rng);
        const double x = g.a2 * std::cos(q[1]) + g.a3 * std::cos(q[1] + q[2]);
        if (std::abs(x) < g.d5) {
          q[3] = std::asin(-x / g.d5) - q[1] - q[2];
          ++shoulder_singular;
        }
      }
      SCOPED_TRACE("sample=" + std::to_string(n) + " q=" + ToString(q));
      const Eigen::Isometry3d target = UrForwardKinematics(g, q);
      int ok = 0;
      ForEachIkSolution(g, target, &ok, [&](const UrIkBranch&, const Vector6d& sol) {
        const Eigen::Isometry3d fk = UrForwardKinematics(g, sol);
        max_error = std::max({max_error, TranslationError(fk, target), RotationError(fk, target)});
        EXPECT_LT(TranslationError(fk, target), 1e-10) << ToString(sol);
        EXPECT_LT(RotationError(fk, target), 1e-10) << ToString(sol);
        if (std::abs(std::sin(sol[4])) < 1e-13) {
          EXPECT_EQ(sol[5], 0.0);
        }
      });
      if (std::abs(std::sin(q[4])) > 1e-12 && std::abs(std::sin(q[2])) > 1e-2) {
        EXPECT_GE(ok, 1);
      }
    }
  }
  EXPECT_GT(shoulder_singular, 50);
  std::cout << "[ ur_kinematics ] near-singular max_err=" << max_error
            << " shoulder_singular_poses=" << shoulder_singular << std::endl;
}

TEST(UrKinematicsTest, SingularWristWithZeroTheta6ReturnsItself) {
  // With theta5 in {0, pi} and theta6 = 0 the convention theta6 := 0 selects q itself.
  constexpr unsigned kSeed = 11u;
  SCOPED_TRACE("seed=" + std::to_string(kSeed));
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (const UrGeometry& g : {UrGeometry::Ur5e(), Ur10e()}) {
    for (int n = 0; n < 500; ++n) {
      Vector6d q;
      for (int i = 0; i < 4; ++i) q[i] = angle(rng);
      q[4] = n % 2 == 0 ? 0.0 : kPi;
      q[5] = 0.0;
      SCOPED_TRACE("sample=" + std::to_string(n) + " q=" + ToString(q));
      const Eigen::Isometry3d target = UrForwardKinematics(g, q);
      int matches = 0;
      for (const UrIkBranch& branch : UrIkBranch::All()) {
        Vector6d sol;
        if (UrInverseKinematics(g, target, branch, &sol) != UrIkStatus::kOk) continue;
        EXPECT_TRUE(IsWrapped(sol)) << ToString(sol);
        if (std::abs(std::sin(sol[4])) < 1e-13) {
          EXPECT_EQ(sol[5], 0.0);
        }
        if (MaxAngleDiff(sol, q) < 1e-7) ++matches;
      }
      // Both wrist branches coincide at the singularity.
      EXPECT_EQ(matches, 2);
    }
  }
}

}  // namespace
}  // namespace ecotraj::dynamics

namespace ecotraj::dynamics {
namespace {

TEST(UrIkStatus, HasStableNames) {
  EXPECT_STREQ(ToString(UrIkStatus::kOk), "ok");
  EXPECT_STREQ(ToString(UrIkStatus::kUnreachable), "unreachable");
  EXPECT_STREQ(ToString(UrIkStatus::kInvalidInput), "invalid_input");
}

}  // namespace
}  // namespace ecotraj::dynamics
