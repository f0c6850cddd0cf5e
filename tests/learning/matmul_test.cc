#include "ecotraj/learning/matmul.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>

namespace ecotraj::learning {
namespace {

// Against Eigen's product at seeded random sizes covering every remainder of the 8 x 4 blocks,
// on sub-blocks of larger matrices (leading dimensions larger than the row counts).
TEST(MatMul, MatchesEigenOnRandomSizesAndStrides) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> size(1, 37);
  for (int trial = 0; trial < 300; ++trial) {
    const int m = size(rng), k = size(rng), n = size(rng);
    const Eigen::MatrixXd a = Eigen::MatrixXd::Random(m + 3, k);
    const Eigen::MatrixXd b = Eigen::MatrixXd::Random(k + 2, n);
    Eigen::MatrixXd c = Eigen::MatrixXd::Constant(m + 5, n, 7.0);
    MatMul(a.data(), m + 3, b.data(), k + 2, c.data(), m + 5, m, k, n);
    const Eigen::MatrixXd want = a.topRows(m) * b.topRows(k);
    EXPECT_LE((c.topRows(m) - want).cwiseAbs().maxCoeff(), 1e-13 * k) << m << " " << k << " " << n;
    EXPECT_TRUE((c.bottomRows(5).array() == 7.0).all()) << "wrote outside C";
  }
}

// Against std::tanh and the forward-mode formulas, on seeded inputs from tiny to saturated
// (and +-0, and sizes that leave every remainder of the 4-wide vectors).
TEST(TanhLayer, MatchesStdTanhAndItsDerivatives) {
  std::mt19937 rng(9);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> exponent(-12.0, 1.6);
  for (int trial = 0; trial < 200; ++trial) {
    const long size = 1 + trial % 67;
    Eigen::ArrayXd z(size), dz(size), ddz(size);
    for (long i = 0; i < size; ++i) {
      z(i) = (normal(rng) < 0 ? -1.0 : 1.0) * std::pow(10.0, exponent(rng));
      dz(i) = normal(rng);
      ddz(i) = normal(rng);
    }
    if (size > 2) z(0) = 0.0, z(1) = -0.0, z(2) = 40.0;
    Eigen::ArrayXd h = z, dh = dz, ddh = ddz;
    TanhLayer(h.data(), dh.data(), ddh.data(), size);
    for (long i = 0; i < size; ++i) {
      const double want = std::tanh(z(i)), g = 1.0 - want * want;
      ASSERT_LE(std::abs(h(i) - want), 5e-16) << "z = " << z(i);
      ASSERT_LE(std::abs(h(i)), 1.0);
      if (z(i) != 0.0) {
        EXPECT_EQ(std::signbit(h(i)), std::signbit(z(i))) << "z = " << z(i);
      }
      EXPECT_NEAR(dh(i), g * dz(i), 1e-15 * (1.0 + std::abs(dz(i))));
      EXPECT_NEAR(ddh(i), g * ddz(i) - 2.0 * want * g * dz(i) * dz(i),
                  1e-15 * (1.0 + std::abs(ddz(i)) + dz(i) * dz(i)));
    }
  }
}

}  // namespace
}  // namespace ecotraj::learning
