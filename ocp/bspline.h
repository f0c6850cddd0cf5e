// Clamped uniform B-spline basis on xi in [0, 1].
//
// Degree p, `segments` m equal intervals; knots 0 (p+1 times), 1/m, ..., (m-1)/m, 1 (p+1 times);
// K = m + p basis functions N_0..N_{K-1}. At any xi exactly p+1 of them are non-zero:
// N_first..N_{first+p}. Clamping gives N_0(0) = 1, N_{K-1}(1) = 1, and only N_0, N_1 (resp.
// N_{K-2}, N_{K-1}) have a non-zero value or first derivative at xi = 0 (resp. 1). So a spline
// sum_j c_j N_j with c_0 = c_1 = c_{K-2} = c_{K-1} = 0 vanishes with its first derivative at
// both ends: that is the oracle's boundary-preserving residual.
#pragma once

#include <vector>

namespace ecotraj::ocp {

class UniformBSpline {
 public:
  static constexpr int kMaxDegree = 7;

  /// degree in [1, kMaxDegree], segments >= 1 (checked with assertions).
  UniformBSpline(int degree, int segments);

  int degree() const { return degree_; }
  int segments() const { return segments_; }
  int num_basis() const { return segments_ + degree_; }

  /// Evaluates the p+1 non-zero basis functions at xi (clamped to [0, 1]) and their first and
  /// second xi-derivatives into values[0..p], d1[0..p], d2[0..p] (any may be null). Returns the
  /// index of the first non-zero function. No allocation.
  int Evaluate(double xi, double* values, double* d1, double* d2) const;

  /// Knot u_j (j in [0, K + p]).
  double Knot(int j) const { return knots_[j]; }

 private:
  int degree_;
  int segments_;
  std::vector<double> knots_;
};

/// Gauss-Legendre nodes and weights on [0, 1] (1 <= points <= 16).
void GaussLegendre01(int points, std::vector<double>* nodes, std::vector<double>* weights);

}  // namespace ecotraj::ocp
