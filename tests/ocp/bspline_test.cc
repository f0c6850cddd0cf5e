// Clamped uniform B-spline basis and Gauss-Legendre rule: partition of unity, derivatives against
// finite differences and an independent Cox-de Boor recursion, the clamping that makes the
// oracle's residual boundary-preserving, symmetry, and exactness of the quadrature.
#include "ecotraj/ocp/bspline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace ecotraj::ocp {
namespace {

constexpr int kSegmentCounts[] = {1, 2, 3, 5, 8, 13};

/// All K basis values (and derivatives) at xi as dense vectors of length K.
struct Dense {
  std::vector<double> n0, n1, n2;
  int first = 0;
};

Dense EvaluateDense(const BSplineBasis& basis, double xi) {
  const int p = basis.degree();
  double v[BSplineBasis::kMaxDegree + 1], d1[BSplineBasis::kMaxDegree + 1],
      d2[BSplineBasis::kMaxDegree + 1];
  Dense out;
  out.n0.assign(basis.num_basis(), 0.0);
  out.n1.assign(basis.num_basis(), 0.0);
  out.n2.assign(basis.num_basis(), 0.0);
  out.first = basis.Evaluate(xi, v, d1, d2);
  for (int r = 0; r <= p; ++r) {
    out.n0[out.first + r] = v[r];
    out.n1[out.first + r] = d1[r];
    out.n2[out.first + r] = d2[r];
  }
  return out;
}

/// The clamped uniform knot vector, written independently of BSplineBasis::Knot.
std::vector<double> KnotVector(int degree, int segments) {
  std::vector<double> knots;
  for (int i = 0; i <= degree; ++i) knots.push_back(0.0);
  for (int i = 1; i < segments; ++i) knots.push_back(static_cast<double>(i) / segments);
  for (int i = 0; i <= degree; ++i) knots.push_back(1.0);
  return knots;
}

/// Textbook recursive Cox-de Boor N_{j,d}(xi), half-open spans, except that the last non-empty
/// span is closed at xi = 1.
double CoxDeBoor(const std::vector<double>& u, int j, int d, double xi) {
  if (d == 0) {
    const double last = u.back();
    if (xi == last) {  // the last non-empty span [u_j, 1] owns xi = 1
      return (u[j] < last && u[j + 1] == last) ? 1.0 : 0.0;
    }
    return (u[j] <= xi && xi < u[j + 1]) ? 1.0 : 0.0;
  }
  double out = 0.0;
  if (u[j + d] > u[j]) out += (xi - u[j]) / (u[j + d] - u[j]) * CoxDeBoor(u, j, d - 1, xi);
  if (u[j + d + 1] > u[j + 1]) {
    out += (u[j + d + 1] - xi) / (u[j + d + 1] - u[j + 1]) * CoxDeBoor(u, j + 1, d - 1, xi);
  }
  return out;
}

/// Sample points: the knots, the end points, and seeded random points.
std::vector<double> SamplePoints(int segments, unsigned seed, int random_count) {
  std::vector<double> xs;
  for (int i = 0; i <= segments; ++i) xs.push_back(static_cast<double>(i) / segments);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int i = 0; i < random_count; ++i) xs.push_back(uniform(rng));
  return xs;
}

TEST(BSplineBasis, SizesAndKnots) {
  for (int p = 1; p <= BSplineBasis::kMaxDegree; ++p) {
    for (int m : kSegmentCounts) {
      const BSplineBasis basis(p, m);
      EXPECT_EQ(basis.degree(), p);
      EXPECT_EQ(basis.segments(), m);
      EXPECT_EQ(basis.num_basis(), m + p);
      const std::vector<double> knots = KnotVector(p, m);
      ASSERT_EQ(static_cast<int>(knots.size()), basis.num_basis() + p + 1);
      for (int j = 0; j < static_cast<int>(knots.size()); ++j) {
        EXPECT_NEAR(basis.Knot(j), knots[j], 1e-15) << "p " << p << " m " << m << " j " << j;
      }
    }
  }
}

TEST(BSplineBasis, PartitionOfUnityAndLocalSupport) {
  const unsigned seed = 20240611;
  for (int p = 1; p <= BSplineBasis::kMaxDegree; ++p) {
    for (int m : kSegmentCounts) {
      const BSplineBasis basis(p, m);
      const double scale1 = p * m, scale2 = scale1 * scale1;  // typical |d1|, |d2|
      for (double xi : SamplePoints(m, seed + 100 * p + m, 200)) {
        SCOPED_TRACE(testing::Message()
                     << "seed " << seed << " degree " << p << " segments " << m << " xi " << xi);
        double v[BSplineBasis::kMaxDegree + 1], d1[BSplineBasis::kMaxDegree + 1],
            d2[BSplineBasis::kMaxDegree + 1];
        const int first = basis.Evaluate(xi, v, d1, d2);
        ASSERT_GE(first, 0);
        ASSERT_LE(first + p, basis.num_basis() - 1);
        // The p+1 functions returned are those whose support [u_j, u_{j+p+1}] contains xi.
        EXPECT_LE(basis.Knot(first + p), xi);
        EXPECT_GE(basis.Knot(first + p + 1), xi);
        double s0 = 0, s1 = 0, s2 = 0;
        for (int r = 0; r <= p; ++r) {
          EXPECT_GE(v[r], -1e-15);
          EXPECT_LE(v[r], 1.0 + 1e-15);
          s0 += v[r];
          s1 += d1[r];
          s2 += d2[r];
        }
        EXPECT_NEAR(s0, 1.0, 1e-14);
        EXPECT_NEAR(s1, 0.0, 1e-12 * scale1);
        EXPECT_NEAR(s2, 0.0, 1e-12 * scale2);
      }
    }
  }
}

TEST(BSplineBasis, ValuesMatchRecursiveCoxDeBoor) {
  const unsigned seed = 7;
  for (int p = 1; p <= BSplineBasis::kMaxDegree; ++p) {
    for (int m : kSegmentCounts) {
      const BSplineBasis basis(p, m);
      const std::vector<double> knots = KnotVector(p, m);
      for (double xi : SamplePoints(m, seed + 100 * p + m, 50)) {
        const Dense dense = EvaluateDense(basis, xi);
        for (int j = 0; j < basis.num_basis(); ++j) {
          EXPECT_NEAR(dense.n0[j], CoxDeBoor(knots, j, p, xi), 1e-14)
              << "seed " << seed << " degree " << p << " segments " << m << " xi " << xi << " j "
              << j;
        }
      }
    }
  }
}

TEST(BSplineBasis, DerivativesMatchCentralDifferences) {
  // d1 against the central difference of the values and d2 against the central difference of d1,
  // at points at least 2 h away from a knot (derivatives of order >= p are discontinuous there).
  const unsigned seed = 99;
  const double h = 1e-6;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int p = 1; p <= BSplineBasis::kMaxDegree; ++p) {
    for (int m : kSegmentCounts) {
      const BSplineBasis basis(p, m);
      int checked = 0;
      while (checked < 60) {
        const double xi = uniform(rng);
        const double to_knot = std::abs(xi * m - std::round(xi * m)) / m;
        if (to_knot < 1e-4) continue;
        ++checked;
        const Dense c = EvaluateDense(basis, xi), plus = EvaluateDense(basis, xi + h),
                    minus = EvaluateDense(basis, xi - h);
        double max1 = 1.0, max2 = 1.0;
        for (int j = 0; j < basis.num_basis(); ++j) {
          max1 = std::max(max1, std::abs(c.n1[j]));
          max2 = std::max(max2, std::abs(c.n2[j]));
        }
        for (int j = 0; j < basis.num_basis(); ++j) {
          const double fd1 = (plus.n0[j] - minus.n0[j]) / (2 * h);
          EXPECT_NEAR(c.n1[j], fd1, 1e-5 * max1) << "seed " << seed << " degree " << p
                                                 << " segments " << m << " xi " << xi << " j " << j;
          if (p >= 2) {  // for p = 1, d1 is piecewise constant and d2 = 0
            const double fd2 = (plus.n1[j] - minus.n1[j]) / (2 * h);
            EXPECT_NEAR(c.n2[j], fd2, 1e-5 * max2)
                << "seed " << seed << " degree " << p << " segments " << m << " xi " << xi << " j "
                << j;
          } else {
            EXPECT_EQ(c.n2[j], 0.0);
          }
        }
      }
    }
  }
}

TEST(BSplineBasis, SecondDerivativeMatchesSecondDifferenceOfValues) {
  // Independent of d1: (N(x+h) - 2 N(x) + N(x-h)) / h^2 with h = 1e-4 (truncation ~ h^2 N''''/12,
  // round-off ~ 1e-16 / h^2), so a looser tolerance.
  const unsigned seed = 1234;
  const double h = 1e-4;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int p = 2; p <= BSplineBasis::kMaxDegree; ++p) {
    for (int m : {1, 3, 8}) {
      const BSplineBasis basis(p, m);
      int checked = 0;
      while (checked < 30) {
        const double xi = uniform(rng);
        if (std::abs(xi * m - std::round(xi * m)) / m < 1e-3) continue;
        ++checked;
        const Dense c = EvaluateDense(basis, xi), plus = EvaluateDense(basis, xi + h),
                    minus = EvaluateDense(basis, xi - h);
        double max2 = 1.0;
        for (double x : c.n2) max2 = std::max(max2, std::abs(x));
        for (int j = 0; j < basis.num_basis(); ++j) {
          const double fd2 = (plus.n0[j] - 2 * c.n0[j] + minus.n0[j]) / (h * h);
          EXPECT_NEAR(c.n2[j], fd2, 1e-3 * max2) << "seed " << seed << " degree " << p
                                                 << " segments " << m << " xi " << xi << " j " << j;
        }
      }
    }
  }
}

TEST(BSplineBasis, ClampedEnds) {
  for (int p = 1; p <= BSplineBasis::kMaxDegree; ++p) {
    for (int m : kSegmentCounts) {
      SCOPED_TRACE(testing::Message() << "degree " << p << " segments " << m);
      const BSplineBasis basis(p, m);
      const int K = basis.num_basis();
      const Dense at0 = EvaluateDense(basis, 0.0);
      EXPECT_EQ(at0.first, 0);
      EXPECT_EQ(at0.n0[0], 1.0);
      EXPECT_NE(at0.n1[0], 0.0);
      EXPECT_NE(at0.n1[1], 0.0);  // K = m + p >= 2
      // N_0'(0) = -p m = -N_1'(0): the first knot interval has length 1/m.
      EXPECT_NEAR(at0.n1[0], -p * m, 1e-12 * p * m);
      EXPECT_NEAR(at0.n1[1], p * m, 1e-12 * p * m);
      for (int j = 1; j < K; ++j) EXPECT_EQ(at0.n0[j], 0.0) << "j " << j;
      for (int j = 2; j < K; ++j) EXPECT_EQ(at0.n1[j], 0.0) << "j " << j;

      const Dense at1 = EvaluateDense(basis, 1.0);
      EXPECT_EQ(at1.first + p, K - 1);
      EXPECT_EQ(at1.n0[K - 1], 1.0);
      EXPECT_NEAR(at1.n1[K - 1], p * m, 1e-12 * p * m);
      EXPECT_NEAR(at1.n1[K - 2], -p * m, 1e-12 * p * m);
      for (int j = 0; j < K - 1; ++j) EXPECT_EQ(at1.n0[j], 0.0) << "j " << j;
      for (int j = 0; j < K - 2; ++j) EXPECT_EQ(at1.n1[j], 0.0) << "j " << j;

      // xi outside [0, 1] is clamped.
      const Dense below = EvaluateDense(basis, -0.3), above = EvaluateDense(basis, 1.7);
      EXPECT_EQ(below.n0, at0.n0);
      EXPECT_EQ(above.n0, at1.n0);
    }
  }
}

TEST(BSplineBasis, MirrorSymmetry) {
  // Uniform clamped knots are symmetric: N_j(xi) = N_{K-1-j}(1 - xi), N_j' = -N'_{K-1-j},
  // N_j'' = N''_{K-1-j}.
  const unsigned seed = 5;
  for (int p = 1; p <= BSplineBasis::kMaxDegree; ++p) {
    for (int m : kSegmentCounts) {
      const BSplineBasis basis(p, m);
      const int K = basis.num_basis();
      const double s1 = p * m, s2 = s1 * s1;
      for (double xi : SamplePoints(m, seed + 100 * p + m, 40)) {
        if (std::abs(xi * m - std::round(xi * m)) < 1e-9 && xi > 0 && xi < 1) continue;
        const Dense a = EvaluateDense(basis, xi), b = EvaluateDense(basis, 1.0 - xi);
        for (int j = 0; j < K; ++j) {
          SCOPED_TRACE(testing::Message() << "seed " << seed << " degree " << p << " segments " << m
                                          << " xi " << xi << " j " << j);
          EXPECT_NEAR(a.n0[j], b.n0[K - 1 - j], 1e-13);
          EXPECT_NEAR(a.n1[j], -b.n1[K - 1 - j], 1e-11 * s1);
          EXPECT_NEAR(a.n2[j], b.n2[K - 1 - j], 1e-10 * s2);
        }
      }
    }
  }
}

TEST(BSplineBasis, BoundaryPreservingSplineVanishesWithItsSlopeAtBothEnds) {
  const unsigned seed = 77;
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int p = 1; p <= BSplineBasis::kMaxDegree; ++p) {
    for (int m : kSegmentCounts) {
      const BSplineBasis basis(p, m);
      const int K = basis.num_basis();
      if (K < 5) continue;
      std::vector<double> c(K, 0.0);
      for (int j = 2; j < K - 2; ++j) c[j] = normal(rng);
      for (double xi : {0.0, 1.0}) {
        const Dense d = EvaluateDense(basis, xi);
        double value = 0, slope = 0;
        for (int j = 0; j < K; ++j) {
          value += c[j] * d.n0[j];
          slope += c[j] * d.n1[j];
        }
        EXPECT_EQ(value, 0.0) << "seed " << seed << " degree " << p << " segments " << m;
        EXPECT_EQ(slope, 0.0) << "seed " << seed << " degree " << p << " segments " << m;
      }
    }
  }
}

TEST(GaussLegendre01, IntegratesPolynomialsOfDegree2nMinus1Exactly) {
  const unsigned seed = 31;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int n = 1; n <= 16; ++n) {
    SCOPED_TRACE(testing::Message() << "points " << n << " seed " << seed);
    std::vector<double> x, w;
    GaussLegendre01(n, &x, &w);
    ASSERT_EQ(static_cast<int>(x.size()), n);
    ASSERT_EQ(static_cast<int>(w.size()), n);
    double sum_w = 0;
    for (int i = 0; i < n; ++i) {
      EXPECT_GT(x[i], 0.0);
      EXPECT_LT(x[i], 1.0);
      EXPECT_GT(w[i], 0.0);
      if (i > 0) {
        EXPECT_GT(x[i], x[i - 1]);
      }
      EXPECT_NEAR(x[i] + x[n - 1 - i], 1.0, 1e-15);  // symmetric nodes and weights
      EXPECT_NEAR(w[i], w[n - 1 - i], 1e-15);
      sum_w += w[i];
    }
    EXPECT_NEAR(sum_w, 1.0, 1e-15);
    // Monomials x^k, k <= 2n - 1: int_0^1 x^k = 1 / (k + 1).
    for (int k = 0; k <= 2 * n - 1; ++k) {
      double q = 0;
      for (int i = 0; i < n; ++i) q += w[i] * std::pow(x[i], k);
      EXPECT_NEAR(q, 1.0 / (k + 1), 2e-15) << "k " << k;
    }
    // A random polynomial of degree 2n - 1.
    std::vector<double> coeff(2 * n);
    double exact = 0;
    for (int k = 0; k < 2 * n; ++k) {
      coeff[k] = uniform(rng);
      exact += coeff[k] / (k + 1);
    }
    double q = 0;
    for (int i = 0; i < n; ++i) {
      double px = 0;
      for (int k = 2 * n - 1; k >= 0; --k) px = px * x[i] + coeff[k];
      q += w[i] * px;
    }
    EXPECT_NEAR(q, exact, 1e-14);
  }
}

TEST(GaussLegendre01, ErrorOnDegree2nIsTheClassicalRemainder) {
  // int_0^1 x^{2n} - Q_n(x^{2n}) = (n!)^4 / ((2n + 1) ((2n)!)^2) > 0: the rule is exactly Gauss,
  // not merely of higher order.
  for (int n = 1; n <= 6; ++n) {
    std::vector<double> x, w;
    GaussLegendre01(n, &x, &w);
    double q = 0;
    for (int i = 0; i < n; ++i) q += w[i] * std::pow(x[i], 2 * n);
    const double remainder =
        std::pow(std::tgamma(n + 1.0), 4) / ((2 * n + 1) * std::pow(std::tgamma(2 * n + 1.0), 2));
    EXPECT_NEAR(1.0 / (2 * n + 1) - q, remainder, 1e-9 * remainder + 1e-16) << "points " << n;
  }
}

}  // namespace
}  // namespace ecotraj::ocp
