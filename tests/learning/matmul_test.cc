#include "ecotraj/learning/matmul.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>

namespace ecotraj::learning {
namespace {

// Against Eigen's product at seeded random sizes covering every remainder of the 8 x 4 blocks
// (and of the masked m % 4 rows),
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

// Exp against std::exp on seeded exponents from -745 to 700 (relative 1e-15), the clamps at the
// ends, and sizes that leave every remainder of the 4-wide vectors.
TEST(Exp, MatchesStdExp) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> wide(-745.0, 700.0), narrow(-40.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const long size = 1 + trial % 23;
    Eigen::ArrayXd x(size);
    for (long i = 0; i < size; ++i) x(i) = trial % 2 ? wide(rng) : narrow(rng);
    if (size > 3) x(0) = 0.0, x(1) = -0.0, x(2) = -700.0, x(3) = -1e300;
    Eigen::ArrayXd y = x;
    Exp(y.data(), size);
    for (long i = 0; i < size; ++i) {
      if (x(i) < -700.0) {
        EXPECT_EQ(y(i), 0.0) << "x = " << x(i);
      } else {
        const double want = std::exp(x(i));
        EXPECT_LE(std::abs(y(i) - want), 1e-15 * want) << "x = " << x(i);
      }
    }
  }
  Eigen::ArrayXd big = Eigen::ArrayXd::Constant(5, 800.0);
  big(1) = std::numeric_limits<double>::quiet_NaN();
  big(4) = std::numeric_limits<double>::quiet_NaN();
  Exp(big.data(), big.size());
  EXPECT_NEAR(big(0), std::exp(700.0), 1e-15 * std::exp(700.0));
  EXPECT_NEAR(big(3), std::exp(700.0), 1e-15 * std::exp(700.0));
  EXPECT_TRUE(std::isnan(big(1)) && std::isnan(big(4)));
}

// A batch gives each entry what it gives alone (the planner's batched limits check relies on
// it): Exp and SinCos of a seeded array against each entry alone, bit for bit, with one entry
// that the vector path leaves to the C library.
TEST(Exp, BatchIsEntryByEntry) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-30.0, 30.0);
  Eigen::ArrayXd x(11);
  for (long i = 0; i < x.size(); ++i) x(i) = u(rng);
  x(1) = 3e7;  // beyond SinCos's vector range: its neighbours must not follow it to libm
  Eigen::ArrayXd all = x, sn(x.size()), cs(x.size());
  Exp(all.data(), all.size());
  SinCos(x.data(), sn.data(), cs.data(), x.size());
  for (long i = 0; i < x.size(); ++i) {
    double one = x(i), s1, c1;
    Exp(&one, 1);
    SinCos(&x(i), &s1, &c1, 1);
    EXPECT_EQ(one, all(i)) << i;
    EXPECT_EQ(s1, sn(i)) << i;
    EXPECT_EQ(c1, cs(i)) << i;
  }
}

// SinCos against std::sin and std::cos (absolute 1e-15) on seeded inputs of every size of
// |x| up to 1e5, the quadrant edges (odd multiples of pi/4, multiples of pi/2, both signs), and
// entries the vector path leaves to the C library (beyond 1e5, infinite, NaN) in the same vector
// as ordinary ones.
TEST(SinCos, MatchesStdSinAndCos) {
  std::mt19937 rng(12);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> exponent(-10.0, 5.0);
  for (int trial = 0; trial < 300; ++trial) {
    const long size = 1 + trial % 29;
    Eigen::ArrayXd x(size);
    for (long i = 0; i < size; ++i) {
      const double sign = normal(rng) < 0 ? -1.0 : 1.0;
      x(i) = trial % 3 == 0 ? sign * (M_PI / 4) * std::floor(std::abs(normal(rng)) * 40.0)
                            : sign * std::pow(10.0, exponent(rng));
    }
    if (trial == 7) x(0) = 0.0, x(1) = -0.0, x(2) = 1e5, x(3) = -1e5, x(4) = M_PI / 2;
    if (trial == 8) {
      x(1) = 3e7;
      x(2) = std::numeric_limits<double>::infinity();
      x(5) = std::numeric_limits<double>::quiet_NaN();
    }
    Eigen::ArrayXd sn(size), cs(size);
    SinCos(x.data(), sn.data(), cs.data(), size);
    for (long i = 0; i < size; ++i) {
      if (!std::isfinite(x(i))) {
        EXPECT_TRUE(std::isnan(sn(i)) && std::isnan(cs(i))) << "x = " << x(i);
        continue;
      }
      EXPECT_LE(std::abs(sn(i) - std::sin(x(i))), 1e-15) << "x = " << x(i);
      EXPECT_LE(std::abs(cs(i) - std::cos(x(i))), 1e-15) << "x = " << x(i);
    }
    if (trial == 7) {
      EXPECT_EQ(sn(0), 0.0);
      EXPECT_EQ(cs(0), 1.0);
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

// Tanh (values alone) gives TanhLayer's h exactly, on the same seeded inputs and sizes.
TEST(Tanh, IsTanhLayersValue) {
  std::mt19937 rng(13);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> exponent(-12.0, 1.6);
  for (int trial = 0; trial < 200; ++trial) {
    const long size = 1 + trial % 67;
    Eigen::ArrayXd z(size), dz = Eigen::ArrayXd::Random(size), ddz = Eigen::ArrayXd::Random(size);
    for (long i = 0; i < size; ++i) {
      z(i) = (normal(rng) < 0 ? -1.0 : 1.0) * std::pow(10.0, exponent(rng));
    }
    if (size > 2) z(0) = 0.0, z(1) = -0.0, z(2) = 40.0;
    Eigen::ArrayXd h = z;
    Tanh(h.data(), size);
    Eigen::ArrayXd want = z;
    TanhLayer(want.data(), dz.data(), ddz.data(), size);
    for (long i = 0; i < size; ++i) {
      ASSERT_EQ(h(i), want(i)) << "z = " << z(i) << ", size " << size;
      ASSERT_EQ(std::signbit(h(i)), std::signbit(want(i)));
    }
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
