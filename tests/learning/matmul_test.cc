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

// The single-precision kernels: MatMul against Eigen's float product (every remainder of the
// 16 x 4 and 8-row masked blocks, strided sub-blocks, nothing written outside C), and TanhLayer
// against std::tanh within 2e-7 (the derivatives by their formulas from that h).
TEST(MatMulFloat, MatchesEigenOnRandomSizesAndStrides) {
  std::mt19937 rng(6);
  std::uniform_int_distribution<int> size(1, 41);
  for (int trial = 0; trial < 300; ++trial) {
    const int m = size(rng), k = size(rng), n = size(rng);
    const Eigen::MatrixXf a = Eigen::MatrixXf::Random(m + 3, k);
    const Eigen::MatrixXf b = Eigen::MatrixXf::Random(k + 2, n);
    Eigen::MatrixXf c = Eigen::MatrixXf::Constant(m + 5, n, 7.0f);
    MatMul(a.data(), m + 3, b.data(), k + 2, c.data(), m + 5, m, k, n);
    const Eigen::MatrixXf want = a.topRows(m) * b.topRows(k);
    EXPECT_LE((c.topRows(m) - want).cwiseAbs().maxCoeff(), 1e-6f * k) << m << " " << k << " " << n;
    EXPECT_TRUE((c.bottomRows(5).array() == 7.0f).all()) << "wrote outside C";
  }
}

TEST(TanhLayerFloat, MatchesStdTanhAndItsDerivatives) {
  std::mt19937 rng(10);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> exponent(-8.0, 1.7);
  for (int trial = 0; trial < 200; ++trial) {
    const long size = 1 + trial % 67;
    Eigen::ArrayXf z(size), dz(size), ddz(size);
    for (long i = 0; i < size; ++i) {
      z(i) = static_cast<float>((normal(rng) < 0 ? -1.0 : 1.0) * std::pow(10.0, exponent(rng)));
      dz(i) = static_cast<float>(normal(rng));
      ddz(i) = static_cast<float>(normal(rng));
    }
    if (trial == 0) z(0) = 0.0f;
    const Eigen::ArrayXf z0 = z, dz0 = dz, ddz0 = ddz;
    TanhLayer(z.data(), dz.data(), ddz.data(), size);
    for (long i = 0; i < size; ++i) {
      const double h = std::tanh(static_cast<double>(z0(i))), g = 1.0 - h * h;
      EXPECT_NEAR(z(i), h, 2e-7) << z0(i);
      EXPECT_NEAR(dz(i), g * dz0(i), 1e-6 * (1.0 + std::abs(dz0(i))));
      EXPECT_NEAR(ddz(i), g * ddz0(i) - 2.0 * h * g * dz0(i) * dz0(i),
                  1e-6 * (1.0 + std::abs(ddz0(i)) + dz0(i) * dz0(i)));
    }
    if (trial == 0) {
      EXPECT_EQ(z(0), 0.0f);
    }
  }
}

}  // namespace
}  // namespace ecotraj::learning
