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

namespace ecotraj::learning {

/// Knots x[0..m) strictly increasing (m >= 2); columns knot_col[j] of y, dy, ddy (n x any) hold
/// the function and its derivatives at x[j]. Writes the interpolant and its derivatives at the
/// query points xq[0..count) (each in [x0, x_{m-1}]; clamped otherwise; ascending order is
/// fastest) into the first `count` columns of out, dout, ddout. Allocates nothing.
void QuinticHermite(const double* x, const int* knot_col, int m,
                    const Eigen::Ref<const Eigen::MatrixXd>& y,
                    const Eigen::Ref<const Eigen::MatrixXd>& dy,
                    const Eigen::Ref<const Eigen::MatrixXd>& ddy, const double* xq, int count,
                    Eigen::Ref<Eigen::MatrixXd> out, Eigen::Ref<Eigen::MatrixXd> dout,
                    Eigen::Ref<Eigen::MatrixXd> ddout);

}  // namespace ecotraj::learning
