#include "ocp/bspline.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace ecotraj::ocp {

UniformBSpline::UniformBSpline(int degree, int segments) : degree_(degree), segments_(segments) {
  assert(degree >= 1 && degree <= kMaxDegree && segments >= 1);
}

double UniformBSpline::Knot(int j) const {
  if (j <= degree_) return 0.0;
  if (j >= segments_ + degree_) return 1.0;
  return static_cast<double>(j - degree_) / segments_;
}

// k-th derivative of N_{span-d+r, d} from the table of non-zero basis values of degrees <= d:
//   D(k, d, r) = d [ D(k-1, d-1, r-1) / (u_{i+d} - u_i) - D(k-1, d-1, r) / (u_{i+d+1} - u_{i+1}) ]
// with i = span - d + r; terms with a zero knot span or an index outside [0, d-1] vanish.
double UniformBSpline::Derivative(int k, int d, int r, int span,
                                  const double (*table)[kMaxDegree + 1]) const {
  if (r < 0 || r > d) return 0.0;
  if (k == 0) return table[d][r];
  if (d == 0) return 0.0;
  const int i = span - d + r;
  double out = 0.0;
  const double left = Knot(i + d) - Knot(i);
  if (left > 0.0) out += Derivative(k - 1, d - 1, r - 1, span, table) / left;
  const double right = Knot(i + d + 1) - Knot(i + 1);
  if (right > 0.0) out -= Derivative(k - 1, d - 1, r, span, table) / right;
  return d * out;
}

int UniformBSpline::Evaluate(double xi, double* values, double* d1, double* d2) const {
  xi = std::clamp(xi, 0.0, 1.0);
  const int p = degree_;
  const int span = p + std::min(static_cast<int>(std::floor(xi * segments_)), segments_ - 1);
  // table[d][r] = N_{span-d+r, d}(xi) (Cox-de Boor triangle).
  double table[kMaxDegree + 1][kMaxDegree + 1] = {};
  double left[kMaxDegree + 1], right[kMaxDegree + 1];
  table[0][0] = 1.0;
  for (int d = 1; d <= p; ++d) {
    left[d] = xi - Knot(span + 1 - d);
    right[d] = Knot(span + d) - xi;
    double saved = 0.0;
    for (int r = 0; r < d; ++r) {
      const double temp = table[d - 1][r] / (right[r + 1] + left[d - r]);
      table[d][r] = saved + right[r + 1] * temp;
      saved = left[d - r] * temp;
    }
    table[d][d] = saved;
  }
  for (int r = 0; r <= p; ++r) {
    if (values) values[r] = table[p][r];
    if (d1) d1[r] = Derivative(1, p, r, span, table);
    if (d2) d2[r] = Derivative(2, p, r, span, table);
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
