#include "ecotraj/ocp/limits.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/rnea.h"

namespace ecotraj::ocp {

const char* ToString(LimitKind kind) {
  switch (kind) {
    case LimitKind::kTorque:
      return "torque";
    case LimitKind::kVelocity:
      return "velocity";
    case LimitKind::kPosition:
      return "position";
  }
  return "unknown";
}

bool LimitCheckOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "LimitCheckOptions: " + m;
    return false;
  };
  if (samples_per_piece < 2) return fail("samples_per_piece must be >= 2");
  if (min_samples < 2) return fail("min_samples must be >= 2");
  for (double x : {relative_tolerance, position_tolerance_rad, active_band}) {
    if (!std::isfinite(x) || x < 0.0) return fail("tolerances must be finite and >= 0");
  }
  return true;
}

double LimitsReport::max_violation() const {
  return std::max(
      {max_torque_ratio - 1.0, max_velocity_ratio - 1.0, max_position_violation_rad, 0.0});
}

bool HasLimits(const dynamics::Model& model) {
  for (const dynamics::JointLimits& l : model.limits) {
    if (l.has_effort() || l.has_velocity() || l.has_lower() || l.has_upper()) return true;
  }
  return false;
}

LimitsReport CheckLimits(const dynamics::Model& model, const Trajectory& trajectory,
                         const LimitCheckOptions& options) {
  const int n = model.nv();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  LimitsReport report;
  report.checked = true;
  std::vector<double> torque(n, 0.0), velocity(n, 0.0), position(n, -kInf);
  bool finite = true;
  dynamics::Data data(model);
  Eigen::VectorXd q(n), v(n), a(n);
  const std::vector<double> breaks = trajectory.Breakpoints();
  const int pieces = std::max(1, static_cast<int>(breaks.size()) - 1);
  const int per_piece =
      std::max(options.samples_per_piece, (options.min_samples - 1 + pieces - 1) / pieces + 1);
  for (int p = 0; p < pieces; ++p) {
    const double t0 = breaks.size() >= 2 ? breaks[p] : 0.0;
    const double t1 = breaks.size() >= 2 ? breaks[p + 1] : trajectory.tf();
    for (int k = 0; k < per_piece; ++k) {
      if (p > 0 && k == 0) continue;  // the previous piece's end
      const double t = t0 + (t1 - t0) * k / (per_piece - 1);
      trajectory.Evaluate(t, q, v, a);
      dynamics::Rnea(model, data, q, v, a);
      ++report.samples;
      if (!q.allFinite() || !v.allFinite() || !data.tau.allFinite()) finite = false;
      for (int i = 0; i < n; ++i) {
        const dynamics::JointLimits& l = model.limits[i];
        if (l.has_effort()) torque[i] = std::max(torque[i], std::abs(data.tau(i)) / l.effort);
        if (l.has_velocity()) velocity[i] = std::max(velocity[i], std::abs(v(i)) / l.velocity);
        if (l.has_upper()) position[i] = std::max(position[i], q(i) - l.upper);
        if (l.has_lower()) position[i] = std::max(position[i], l.lower - q(i));
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    const dynamics::JointLimits& l = model.limits[i];
    report.max_torque_ratio = std::max(report.max_torque_ratio, torque[i]);
    report.max_velocity_ratio = std::max(report.max_velocity_ratio, velocity[i]);
    report.max_position_violation_rad = std::max(report.max_position_violation_rad, position[i]);
    auto add = [&](LimitKind kind, double peak, bool active, bool violated) {
      if (active || violated) {
        report.active.push_back({i, model.joint_names[i], kind, peak, violated});
      }
    };
    if (l.has_effort()) {
      add(LimitKind::kTorque, torque[i], torque[i] >= 1.0 - options.active_band,
          torque[i] > 1.0 + options.relative_tolerance);
    }
    if (l.has_velocity()) {
      add(LimitKind::kVelocity, velocity[i], velocity[i] >= 1.0 - options.active_band,
          velocity[i] > 1.0 + options.relative_tolerance);
    }
    if (l.has_lower() || l.has_upper()) {
      add(LimitKind::kPosition, position[i], position[i] >= -options.active_band,
          position[i] > options.position_tolerance_rad);
    }
  }
  report.feasible = finite && std::none_of(report.active.begin(), report.active.end(),
                                           [](const ActiveLimit& l) { return l.violated; });
  if (!finite) {
    report.max_torque_ratio = report.max_velocity_ratio = report.max_position_violation_rad = kInf;
  }
  return report;
}

}  // namespace ecotraj::ocp
