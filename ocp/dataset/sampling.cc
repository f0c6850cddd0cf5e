#include "ecotraj/ocp/dataset/sampling.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/ocp/prior.h"
#include "ecotraj/ocp/residual_spline.h"

namespace ecotraj::ocp {

int SampleIntervals(double tf, double rate_hz) {
  return std::max(1, static_cast<int>(std::ceil(tf * rate_hz - 1e-9)));
}

SampleRows SampleTrajectory(const Task& task, const Trajectory& trajectory, double rate_hz,
                            int traj) {
  const int n = static_cast<int>(task.q0.size());
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw InvalidArgument("rate_hz = " + FormatExact(rate_hz) + " must be finite and > 0");
  }
  if (task.qf.size() != n || trajectory.nv() != n) {
    throw InvalidArgument("the task has " + std::to_string(n) + "/" +
                          std::to_string(task.qf.size()) + " (q0/qf) entries, the trajectory " +
                          std::to_string(trajectory.nv()) + " joints");
  }
  if (!(task.tf > 0.0) || trajectory.tf() != task.tf) {
    throw InvalidArgument("the trajectory lasts " + FormatExact(trajectory.tf()) + " s, the task " +
                          FormatExact(task.tf) + " s");
  }
  const auto* spline = dynamic_cast<const ResidualSplineTrajectory*>(&trajectory);
  if (spline != nullptr && (spline->task().q0 != task.q0 || spline->task().qf != task.qf)) {
    throw InvalidArgument("the trajectory is of another task (q0 or qf differ)");
  }
  const CubicPrior prior(task.q0, task.qf, task.tf);
  const int steps = SampleIntervals(task.tf, rate_hz);
  SampleRows rows;
  rows.Resize(steps + 1, n);
  Eigen::VectorXd r(n), dr(n), ddr(n), p(n), pv(n), pa(n), q(n), v(n), a(n);
  for (int k = 0; k <= steps; ++k) {
    const double t = k == steps ? task.tf : k / rate_hz;
    const double xi = k == steps ? 1.0 : t / task.tf;
    if (spline != nullptr) {
      spline->EvaluateResidual(xi, r, dr, ddr);
      spline->prior().Evaluate(t, p, pv, pa);
    } else {
      trajectory.Evaluate(t, q, v, a);
      prior.Evaluate(t, p, pv, pa);
      r = q - p;
    }
    rows.traj[k] = traj;
    rows.xi(k) = xi;
    rows.t(k) = t;
    rows.tf(k) = task.tf;
    rows.q0.row(k) = task.q0.transpose();
    rows.qf.row(k) = task.qf.transpose();
    rows.prior.row(k) = p.transpose();
    rows.residual.row(k) = r.transpose();
    rows.q.row(k) = (p + r).transpose();
  }
  return rows;
}

}  // namespace ecotraj::ocp
