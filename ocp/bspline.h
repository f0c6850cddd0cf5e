// Clamped B-spline basis on xi in [0, 1], with uniform or end-graded knots.
//
// Degree p, `segments` m intervals with breakpoints b_s = g(s / m), s = 0..m, where
//     g(z) = z - a sin(2 pi z) / (2 pi),   a = grading in [0, 1)
// (a = 0: uniform; a > 0: intervals near xi = 0 and 1 shrink by the factor 1 - a, those in the
// middle grow by 1 + a, to resolve the boundary layers of minimum-energy motions). Knots:
// 0 (p+1 times), b_1, ..., b_{m-1}, 1 (p+1 times); K = m + p basis functions N_0..N_{K-1}. At any
// xi exactly p+1 of them are non-zero: N_first..N_{first+p}. Clamping gives N_0(0) = 1, N_{K-1}(1)
// = 1, and only N_0, N_1 (resp. N_{K-2}, N_{K-1}) have a non-zero value or first derivative at xi =
// 0 (resp. 1). So a spline sum_j c_j N_j with c_0 = c_1 = c_{K-2} = c_{K-1} = 0 vanishes with its
// first derivative at both ends: that is the oracle's boundary-preserving residual.
#pragma once

#include <vector>

namespace ecotraj::ocp {

class BSplineBasis {
 public:
  static constexpr int kMaxDegree = 7;

  /// degree in [1, kMaxDegree], segments >= 1, grading in [0, 1) (checked with assertions).
  BSplineBasis(int degree, int segments, double grading = 0.0);

  int degree() const { return degree_; }
  int segments() const { return segments_; }
  double grading() const { return grading_; }
  int num_basis() const { return segments_ + degree_; }
  /// Breakpoint b_s, s in [0, segments]: the ends of the polynomial pieces.
  double Breakpoint(int s) const { return knots_[degree_ + s]; }

  /// Evaluates the p+1 non-zero basis functions at xi (clamped to [0, 1]) and their first and
  /// second xi-derivatives into values[0..p], d1[0..p], d2[0..p] (any may be null). Returns the
  /// index of the first non-zero function. No allocation.
  int Evaluate(double xi, double* values, double* d1, double* d2) const;

  /// Knot u_j (j in [0, K + p]).
  double Knot(int j) const { return knots_[j]; }

 private:
  int degree_;
  int segments_;
  double grading_;
  std::vector<double> knots_;
};

/// Gauss-Legendre nodes and weights on [0, 1] (1 <= points <= 16).
void GaussLegendre01(int points, std::vector<double>* nodes, std::vector<double>* weights);

}  // namespace ecotraj::ocp
