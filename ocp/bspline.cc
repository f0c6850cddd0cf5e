#include "ecotraj/ocp/bspline.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace ecotraj::ocp {

BSplineBasis::BSplineBasis(int degree, int segments, double grading)
    : degree_(degree), segments_(segments), grading_(grading) {
  assert(degree >= 1 && degree <= kMaxDegree && segments >= 1 && grading >= 0.0 && grading < 1.0);
  knots_.resize(segments + 2 * degree + 1);
  for (int j = 0; j < static_cast<int>(knots_.size()); ++j) {
    if (j <= degree) {
      knots_[j] = 0.0;
    } else if (j >= segments + degree) {
      knots_[j] = 1.0;
    } else {
      const double z = static_cast<double>(j - degree) / segments;
      knots_[j] = z - grading * std::sin(2.0 * M_PI * z) / (2.0 * M_PI);
    }
  }
}

int BSplineBasis::Evaluate(double xi, double* values, double* d1, double* d2) const {
  xi = std::clamp(xi, 0.0, 1.0);
  const int p = degree_;
  int interval;
  if (grading_ == 0.0) {
    interval = std::min(static_cast<int>(std::floor(xi * segments_)), segments_ - 1);
  } else {
    // Last breakpoint b_s <= xi among b_0..b_{m-1}.
    const auto first = knots_.begin() + p, last = knots_.begin() + p + segments_;
    interval = static_cast<int>(std::upper_bound(first, last, xi) - first) - 1;
    interval = std::clamp(interval, 0, segments_ - 1);
  }
  const int span = p + interval;
  const double* u = knots_.data();
  // table[d][r] = N_{span-d+r, d}(xi) (Cox-de Boor triangle).
  double table[kMaxDegree + 1][kMaxDegree + 1];
  double left[kMaxDegree + 1], right[kMaxDegree + 1];
  table[0][0] = 1.0;
  for (int d = 1; d <= p; ++d) {
    left[d] = xi - u[span + 1 - d];
    right[d] = u[span + d] - xi;
    double saved = 0.0;
    for (int r = 0; r < d; ++r) {
      const double temp = table[d - 1][r] / (right[r + 1] + left[d - r]);
      table[d][r] = saved + right[r + 1] * temp;
      saved = left[d - r] * temp;
    }
    table[d][d] = saved;
  }
  // N_{i,d} from the table (zero outside its support); 1 / (u_b - u_a) or 0 for an empty span.
  auto basis = [&](int i, int d) {
    const int r = i - span + d;
    return (d >= 0 && r >= 0 && r <= d) ? table[d][r] : 0.0;
  };
  auto inv = [&](int a, int b) { return u[b] > u[a] ? 1.0 / (u[b] - u[a]) : 0.0; };
  for (int r = 0; r <= p; ++r) {
    const int i = span - p + r;
    if (values) values[r] = table[p][r];
    // N'_{i,p} = p [N_{i,p-1} / (u_{i+p} - u_i) - N_{i+1,p-1} / (u_{i+p+1} - u_{i+1})].
    if (d1)
      d1[r] = p * (basis(i, p - 1) * inv(i, i + p) - basis(i + 1, p - 1) * inv(i + 1, i + p + 1));
    if (d2) {
      if (p < 2) {
        d2[r] = 0.0;
      } else {
        const double a =
            basis(i, p - 2) * inv(i, i + p - 1) - basis(i + 1, p - 2) * inv(i + 1, i + p);
        const double b =
            basis(i + 1, p - 2) * inv(i + 1, i + p) - basis(i + 2, p - 2) * inv(i + 2, i + p + 1);
        d2[r] = p * (p - 1) * (a * inv(i, i + p) - b * inv(i + 1, i + p + 1));
      }
    }
  }
  return span - p;
}

void GaussLegendre01(int points, std::vector<double>* nodes, std::vector<double>* weights) {
  assert(points >= 1 && points <= 16);
  nodes->resize(points);
  weights->resize(points);
  // Newton iteration on the Legendre polynomial P_n from the Chebyshev-like initial guess.
  for (int i = 0; i < points; ++i) {
    double x = std::cos(M_PI * (i + 0.75) / (points + 0.5));
    double dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= points; ++k) {
        const double pk = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = pk;
      }
      if (points == 1) p0 = 1.0, p1 = x;
      dp = points * (x * p1 - p0) / (x * x - 1.0);
      const double dx = p1 / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    (*nodes)[points - 1 - i] = 0.5 * (x + 1.0);
    (*weights)[points - 1 - i] = 1.0 / ((1.0 - x * x) * dp * dp);  // (2 / ((1-x^2) dp^2)) / 2
  }
}

}  // namespace ecotraj::ocp
