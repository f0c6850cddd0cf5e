// 2pi-equivalents (dynamics/joint_wrap.h): known answers for continuous and limited joints, the
// limits winning over nearness, ties and rounding at a limit, and a seeded property test against
// a brute-force search over k.
#include "ecotraj/dynamics/joint_wrap.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "ecotraj/dynamics/robot_loader.h"

namespace ecotraj::dynamics {
namespace {

constexpr double kPi = M_PI;
const double kInf = std::numeric_limits<double>::infinity();

TEST(NearestEquivalent, ContinuousJointTakesTheNearestTurn) {
  EXPECT_DOUBLE_EQ(NearestEquivalent(-3.0, 3.0, -kInf, kInf), -3.0 + 2 * kPi);
  EXPECT_DOUBLE_EQ(NearestEquivalent(3.0, -3.0, -kInf, kInf), 3.0 - 2 * kPi);
  EXPECT_DOUBLE_EQ(NearestEquivalent(0.5, 0.0, -kInf, kInf), 0.5) << "already nearest";
  EXPECT_DOUBLE_EQ(NearestEquivalent(0.1, 20.0, -kInf, kInf), 0.1 + 6 * kPi) << "several turns";
  EXPECT_DOUBLE_EQ(NearestEquivalent(0.1, -20.0, -kInf, kInf), 0.1 - 6 * kPi);
}

TEST(NearestEquivalent, LimitedJointStaysInsideItsLimits) {
  // UR5e shoulder_pan: +-2 pi. From the IK's -3.0 towards a start at 3.0: the short way fits.
  EXPECT_DOUBLE_EQ(NearestEquivalent(-3.0, 3.0, -2 * kPi, 2 * kPi), -3.0 + 2 * kPi);
  // Elbow: +-pi. The short way (-3.0 + 2 pi = 3.28) is outside: keep the long way.
  EXPECT_DOUBLE_EQ(NearestEquivalent(-3.0, 3.0, -kPi, kPi), -3.0);
  // The nearest admissible one, not the nearest: reference 10 rad, limits +-2 pi.
  EXPECT_DOUBLE_EQ(NearestEquivalent(-0.5, 10.0, -2 * kPi, 2 * kPi), -0.5 + 2 * kPi);
  EXPECT_DOUBLE_EQ(NearestEquivalent(0.5, 10.0, -2 * kPi, 2 * kPi), 0.5);
  // A q outside the limits is moved inside when an equivalent fits.
  EXPECT_DOUBLE_EQ(NearestEquivalent(4.0, 0.0, -kPi, kPi), 4.0 - 2 * kPi);
  // ... and returned as it is when none fits (a window narrower than 2 pi that misses it).
  EXPECT_DOUBLE_EQ(NearestEquivalent(2.0, 0.0, -1.0, 1.0), 2.0);
  // One-sided limits.
  EXPECT_DOUBLE_EQ(NearestEquivalent(0.5, -10.0, 0.0, kInf), 0.5);
  EXPECT_DOUBLE_EQ(NearestEquivalent(0.5, 10.0, -kInf, 1.0), 0.5);
}

TEST(NearestEquivalent, TiesAndLimitsExactly) {
  // |q - reference| = pi: both neighbours are as near; the larger k is taken.
  EXPECT_DOUBLE_EQ(NearestEquivalent(0.0, kPi, -kInf, kInf), 2 * kPi);
  EXPECT_DOUBLE_EQ(NearestEquivalent(0.0, -kPi, -kInf, kInf), 0.0);
  // An equivalent exactly on a limit is inside.
  EXPECT_EQ(NearestEquivalent(0.0, 7.0, -2 * kPi, 2 * kPi), 2 * kPi);
  EXPECT_EQ(NearestEquivalent(kPi, -kPi, -kPi, kPi), -kPi);
  // Never a few ulps past a limit.
  const double upper = std::nextafter(-1.0 + 2 * kPi, 0.0);
  const double v = NearestEquivalent(-1.0, 5.0, -10.0, upper);
  EXPECT_LE(v, upper);
  EXPECT_DOUBLE_EQ(v, -1.0) << "its equivalent just past the limit is not admissible";
}

TEST(NearestEquivalent, NonFiniteIsReturnedAsItIs) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(NearestEquivalent(nan, 0.0, -kPi, kPi)));
  EXPECT_EQ(NearestEquivalent(0.3, nan, -kPi, kPi), 0.3);
  EXPECT_EQ(NearestEquivalent(0.3, kInf, -kInf, kInf), 0.3);
}

// Against a brute-force search over k in [-8, 8] (seeded).
TEST(NearestEquivalent, MatchesBruteForceOverK) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-12.0, 12.0), width(0.5, 20.0);
  std::bernoulli_distribution continuous(0.3);
  for (int trial = 0; trial < 20000; ++trial) {
    const double q = angle(rng), reference = angle(rng);
    double lower = -kInf, upper = kInf;
    if (!continuous(rng)) {
      lower = angle(rng);
      upper = lower + width(rng);
    }
    double best_distance = kInf;
    bool any = false;
    for (int k = -8; k <= 8; ++k) {
      const double v = q + 2 * kPi * k;
      if (v < lower || v > upper) continue;
      any = true;
      best_distance = std::min(best_distance, std::abs(v - reference));
    }
    const double got = NearestEquivalent(q, reference, lower, upper);
    if (!any) {
      EXPECT_EQ(got, q) << trial;
      continue;
    }
    EXPECT_GE(got, lower) << trial;
    EXPECT_LE(got, upper) << trial;
    EXPECT_NEAR(std::abs(got - reference), best_distance, 1e-9) << trial;
    EXPECT_NEAR(std::remainder(got - q, 2 * kPi), 0.0, 1e-9) << trial;
  }
}

TEST(NearestEquivalent, PerJointWithTheModelsLimits) {
  const Robot ur5e = LoadRobot("ur5e");
  Eigen::VectorXd q(6), reference(6);
  q << -3.0, 0.1, -3.0, 3.1, -1.0, 0.0;
  reference << 3.0, 0.0, 3.0, -3.1, -1.0, 5.0;
  const Eigen::VectorXd got = NearestEquivalent(ur5e.model, q, reference);
  Eigen::VectorXd expected(6);
  expected << -3.0 + 2 * kPi, 0.1, -3.0 /* elbow: +-pi */, 3.1 - 2 * kPi, -1.0, 2 * kPi;
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(got(i), expected(i)) << i;
  const Robot pendulum = LoadRobot("pendulum");  // continuous
  EXPECT_DOUBLE_EQ(NearestEquivalent(pendulum.model, Eigen::VectorXd::Constant(1, 0.2),
                                     Eigen::VectorXd::Constant(1, 13.0))(0),
                   0.2 + 4 * kPi);
}

}  // namespace
}  // namespace ecotraj::dynamics
