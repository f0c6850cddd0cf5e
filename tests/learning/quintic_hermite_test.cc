#include "ecotraj/learning/quintic_hermite.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace ecotraj::learning {
namespace {

// A quintic per row, with its derivatives.
struct Quintics {
  Eigen::MatrixXd c;  // rows x 6 coefficients
  void At(double x, Eigen::Ref<Eigen::VectorXd> y, Eigen::Ref<Eigen::VectorXd> dy,
          Eigen::Ref<Eigen::VectorXd> ddy) const {
    y.setZero();
    dy.setZero();
    ddy.setZero();
    for (int p = 0; p < 6; ++p) {
      y += c.col(p) * std::pow(x, p);
      if (p >= 1) dy += c.col(p) * (p * std::pow(x, p - 1));
      if (p >= 2) ddy += c.col(p) * (p * (p - 1) * std::pow(x, p - 2));
    }
  }
};

// Random sorted knots on [a, b] including both ends; the columns stored in a shuffled order.
void Knots(std::mt19937* rng, int m, double a, double b, std::vector<double>* x,
           std::vector<int>* col) {
  std::uniform_real_distribution<double> u(a, b);
  x->assign(m, 0.0);
  (*x)[0] = a;
  (*x)[m - 1] = b;
  for (int j = 1; j < m - 1; ++j) (*x)[j] = u(*rng);
  std::sort(x->begin(), x->end());
  col->resize(m);
  for (int j = 0; j < m; ++j) (*col)[j] = j;
  std::shuffle(col->begin(), col->end(), *rng);
}

TEST(QuinticHermite, ReproducesQuinticsAndTheKnotsExactly) {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 200; ++trial) {
    Quintics f{Eigen::MatrixXd(3, 6)};
    for (int i = 0; i < f.c.size(); ++i) f.c.data()[i] = normal(rng);
    std::vector<double> x;
    std::vector<int> col;
    const int m = 2 + trial % 9;
    Knots(&rng, m, -1.0, 2.0, &x, &col);
    Eigen::MatrixXd y(3, m), dy(3, m), ddy(3, m);
    for (int j = 0; j < m; ++j) f.At(x[j], y.col(col[j]), dy.col(col[j]), ddy.col(col[j]));

    // Query: every knot, then random points, then two beyond the ends (clamped).
    std::vector<double> xq = x;
    std::uniform_real_distribution<double> u(-1.0, 2.0);
    for (int k = 0; k < 50; ++k) xq.push_back(u(rng));
    xq.push_back(-3.0);
    xq.push_back(5.0);
    const int count = static_cast<int>(xq.size());
    Eigen::MatrixXd o(3, count), d(3, count), dd(3, count);
    QuinticHermite(x.data(), col.data(), m, y, dy, ddy, xq.data(), count, o, d, dd);
    for (int j = 0; j < m; ++j) {
      EXPECT_EQ(o.col(j), y.col(col[j])) << "knot " << j;
      // Derivatives pass through a scaling by h and back: exact up to rounding (and exactly
      // zero where they are zero).
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(d(i, j), dy(i, col[j]), 1e-14 * std::abs(dy(i, col[j])));
        EXPECT_NEAR(dd(i, j), ddy(i, col[j]), 1e-14 * std::abs(ddy(i, col[j])));
      }
    }
    Eigen::VectorXd ey(3), ed(3), edd(3);
    for (int k = m; k < count; ++k) {
      f.At(std::min(2.0, std::max(-1.0, xq[k])), ey, ed, edd);
      EXPECT_LE((o.col(k) - ey).cwiseAbs().maxCoeff(), 1e-11);
      EXPECT_LE((d.col(k) - ed).cwiseAbs().maxCoeff(), 1e-10);
      EXPECT_LE((dd.col(k) - edd).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
}

// On a smooth non-polynomial function the error falls as h^6, h^5 and h^4.
TEST(QuinticHermite, ConvergesAtTheHermiteOrders) {
  auto err = [](int m) {
    std::vector<double> x(m);
    std::vector<int> col(m);
    Eigen::MatrixXd y(1, m), dy(1, m), ddy(1, m);
    for (int j = 0; j < m; ++j) {
      x[j] = 3.0 * j / (m - 1);
      col[j] = j;
      y(0, j) = std::sin(2 * x[j]);
      dy(0, j) = 2 * std::cos(2 * x[j]);
      ddy(0, j) = -4 * std::sin(2 * x[j]);
    }
    const int count = 1001;
    std::vector<double> xq(count);
    for (int k = 0; k < count; ++k) xq[k] = 3.0 * k / (count - 1);
    Eigen::MatrixXd o(1, count), d(1, count), dd(1, count);
    QuinticHermite(x.data(), col.data(), m, y, dy, ddy, xq.data(), count, o, d, dd);
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    for (int k = 0; k < count; ++k) {
      e(0) = std::max(e(0), std::abs(o(0, k) - std::sin(2 * xq[k])));
      e(1) = std::max(e(1), std::abs(d(0, k) - 2 * std::cos(2 * xq[k])));
      e(2) = std::max(e(2), std::abs(dd(0, k) + 4 * std::sin(2 * xq[k])));
    }
    return e;
  };
  const Eigen::Vector3d coarse = err(9), fine = err(17);  // h halves
  EXPECT_GT(coarse(0) / fine(0), std::pow(2.0, 5.5));
  EXPECT_GT(coarse(1) / fine(1), std::pow(2.0, 4.5));
  EXPECT_GT(coarse(2) / fine(2), std::pow(2.0, 3.5));
  EXPECT_LT(fine(0), 1e-7);
}

}  // namespace
}  // namespace ecotraj::learning
