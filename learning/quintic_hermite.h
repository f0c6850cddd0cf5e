// Piecewise quintic Hermite interpolation of vector functions from their values and first two
// derivatives at sorted knots: on [x_j, x_j+1] the unique quintic matching y, y', y'' at both
// ends, so the interpolant is C2, reproduces every knot value and derivative exactly (the basis
// is exactly 1 or 0 at u = 0 and u = 1), reproduces quintics exactly, and converges as h^6
// (values), h^5 (first) and h^4 (second derivatives) for smooth functions.
//
// The planner uses it to sample the best candidate at the output rate from the regressor's
// xi-derivatives at the score nodes and both ends, instead of evaluating the regressor at every
// output point (planner/planner_options.h, PlannerOptions::exact_output).
#pragma once

#include <Eigen/Core>
#include <algorithm>

namespace ecotraj::learning {

/// Knots x[0..m) strictly increasing (m >= 2); columns knot_col[j] of y, dy, ddy (n x any) hold
/// the function and its derivatives at x[j]. Writes the interpolant and its derivatives at the
/// query points xq[0..count) (each in [x0, x_{m-1}]; clamped otherwise; ascending order is
/// fastest) into the first `count` columns of out, dout, ddout. Allocates nothing.
inline void QuinticHermite(const double* x, const int* knot_col, int m,
                           const Eigen::Ref<const Eigen::MatrixXd>& y,
                           const Eigen::Ref<const Eigen::MatrixXd>& dy,
                           const Eigen::Ref<const Eigen::MatrixXd>& ddy, const double* xq,
                           int count, Eigen::Ref<Eigen::MatrixXd> out,
                           Eigen::Ref<Eigen::MatrixXd> dout, Eigen::Ref<Eigen::MatrixXd> ddout) {
  int j = 0;  // segment [x_j, x_j+1]
  for (int k = 0; k < count; ++k) {
    const double xk = std::min(x[m - 1], std::max(x[0], xq[k]));
    if (xk < x[j]) j = 0;
    while (j < m - 2 && xk > x[j + 1]) ++j;
    const double h = x[j + 1] - x[j];
    const double u = (xk - x[j]) / h;
    const double u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
    // Basis (value, d/du, d2/du2) for y0, h y0', h^2 y0'', y1, h y1', h^2 y1''.
    const double b[6] = {1 - 10 * u3 + 15 * u4 - 6 * u5,    u - 6 * u3 + 8 * u4 - 3 * u5,
                         0.5 * (u2 - 3 * u3 + 3 * u4 - u5), 10 * u3 - 15 * u4 + 6 * u5,
                         -4 * u3 + 7 * u4 - 3 * u5,         0.5 * (u3 - 2 * u4 + u5)};
    const double db[6] = {-30 * u2 + 60 * u3 - 30 * u4,
                          1 - 18 * u2 + 32 * u3 - 15 * u4,
                          0.5 * (2 * u - 9 * u2 + 12 * u3 - 5 * u4),
                          30 * u2 - 60 * u3 + 30 * u4,
                          -12 * u2 + 28 * u3 - 15 * u4,
                          0.5 * (3 * u2 - 8 * u3 + 5 * u4)};
    const double ddb[6] = {-60 * u + 180 * u2 - 120 * u3,
                           -36 * u + 96 * u2 - 60 * u3,
                           0.5 * (2 - 18 * u + 36 * u2 - 20 * u3),
                           60 * u - 180 * u2 + 120 * u3,
                           -24 * u + 84 * u2 - 60 * u3,
                           0.5 * (6 * u - 24 * u2 + 20 * u3)};
    const int c0 = knot_col[j], c1 = knot_col[j + 1];
    const auto y0 = y.col(c0), y1 = y.col(c1);
    const auto d0 = h * dy.col(c0), d1 = h * dy.col(c1);
    const auto e0 = (h * h) * ddy.col(c0), e1 = (h * h) * ddy.col(c1);
    out.col(k) = b[0] * y0 + b[1] * d0 + b[2] * e0 + b[3] * y1 + b[4] * d1 + b[5] * e1;
    dout.col(k) = (db[0] * y0 + db[1] * d0 + db[2] * e0 + db[3] * y1 + db[4] * d1 + db[5] * e1) / h;
    ddout.col(k) =
        (ddb[0] * y0 + ddb[1] * d0 + ddb[2] * e0 + ddb[3] * y1 + ddb[4] * d1 + ddb[5] * e1) /
        (h * h);
  }
}

}  // namespace ecotraj::learning
