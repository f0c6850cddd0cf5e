// A synthetic residual dataset with a known answer, shared by the learning tests: nv = 2,
// 21 samples per task at xi = 0, 0.05, ..., 1, q0 and qf uniform in [-1, 1], tf in [1, 2], and
//     r(xi) = s(xi) * 0.2 sin(2 pi xi) (qf - q0),   q = prior + r.
#pragma once

#include <cmath>
#include <random>

#include "ecotraj/learning/residual_dataset.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning::testing {

inline ResidualDataset SyntheticResiduals(int tasks, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int per = 21, n = 2;
  ResidualDataset d;
  d.nv = n;
  d.system = d.robot = "synthetic";
  d.hash = "0";
  d.inputs.resize(tasks * per, 2 * n + 2);
  d.residual.resize(tasks * per, n);
  d.q.resize(tasks * per, n);
  for (int t = 0; t < tasks; ++t) {
    Eigen::VectorXd q0(n), qf(n);
    for (int i = 0; i < n; ++i) q0(i) = u(rng), qf(i) = u(rng);
    const double tf = 1.0 + 0.5 * (u(rng) + 1.0);
    for (int k = 0; k < per; ++k) {
      const int row = t * per + k;
      const double xi = k / (per - 1.0);
      d.inputs.row(row) << xi, q0.transpose(), qf.transpose(), tf;
      const Eigen::VectorXd r =
          ocp::BoundaryScaling(xi).value * 0.2 * std::sin(2 * M_PI * xi) * (qf - q0);
      d.residual.row(row) = r.transpose();
      d.q.row(row) = (q0 + ocp::CubicBlend(xi).value * (qf - q0) + r).transpose();
      d.trajectory.push_back(t);
    }
  }
  return d;
}

}  // namespace ecotraj::learning::testing
