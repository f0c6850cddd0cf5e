#include "ecotraj/ocp/limits.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/rnea_batch.h"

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
  if (screen_stride < 1) return fail("screen_stride must be >= 1");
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

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// One pass of the check: `per_piece` uniformly spaced times on every piece (both ends; a
// piece's first time is the previous piece's last, taken once), evaluated in batches
// (Trajectory::EvaluateMany), the torques by RNEA. Keeps, per joint, the peak torque and
// velocity ratios and the largest position excursion; with `curvature`, also per joint and
// quantity (u_i / effort_i, v_i / velocity_i, q_i) the largest |second difference| of
// consecutive samples within a piece.
struct Pass {
  explicit Pass(int n)
      : torque(n, 0.0), velocity(n, 0.0), position(n, -kInfinity), curvature(3 * n, 0.0) {}
  std::vector<double> torque, velocity, position, curvature;
  bool finite = true;
  int samples = 0;
};

Pass RunPass(const dynamics::Model& model, const Trajectory& trajectory,
             const std::vector<double>& breaks, int per_piece, bool curvature) {
  constexpr int kBatch = 128;
  const int n = model.nv();
  const int pieces = std::max(1, static_cast<int>(breaks.size()) - 1);
  Pass pass(n);
  dynamics::Data data(model);
  const dynamics::RneaBatch rnea(model);
  Eigen::MatrixXd q(n, kBatch), v(n, kBatch), a(n, kBatch), tau(n, kBatch);
  std::vector<double> t(kBatch);
  // Samples of the current piece already in `history` before this one: 0 at the first time,
  // 1 after a breakpoint (the shared sample), -1 = go on counting.
  std::vector<int> restart(kBatch, -1);
  // The last two samples of the current piece, per quantity, and how many there are.
  Eigen::MatrixXd history(3 * n, 2);
  int in_piece = 0;
  Eigen::VectorXd x(3 * n);
  auto flush = [&](int count) {
    trajectory.EvaluateMany(t.data(), count, q, v, a);
    rnea.Compute(count, q.data(), v.data(), a.data(), n, tau.data(), nullptr, n, &data);
    for (int g = 0; g < count; ++g) {
      ++pass.samples;
      if (!q.col(g).allFinite() || !v.col(g).allFinite() || !tau.col(g).allFinite()) {
        pass.finite = false;
      }
      for (int i = 0; i < n; ++i) {
        const dynamics::JointLimits& l = model.limits[i];
        x(3 * i) = l.has_effort() ? tau(i, g) / l.effort : 0.0;
        x(3 * i + 1) = l.has_velocity() ? v(i, g) / l.velocity : 0.0;
        x(3 * i + 2) = q(i, g);
        pass.torque[i] = std::max(pass.torque[i], std::abs(x(3 * i)));
        pass.velocity[i] = std::max(pass.velocity[i], std::abs(x(3 * i + 1)));
        if (l.has_upper()) pass.position[i] = std::max(pass.position[i], q(i, g) - l.upper);
        if (l.has_lower()) pass.position[i] = std::max(pass.position[i], l.lower - q(i, g));
      }
      if (!curvature) continue;
      if (restart[g] >= 0) in_piece = restart[g];
      if (in_piece >= 2) {
        for (int c = 0; c < 3 * n; ++c) {
          const double d = std::abs(x(c) - 2.0 * history(c, 1) + history(c, 0));
          pass.curvature[c] = std::max(pass.curvature[c], std::isfinite(d) ? d : kInfinity);
        }
      }
      history.col(0) = history.col(1);
      history.col(1) = x;
      in_piece = std::min(in_piece + 1, 2);
    }
  };
  int count = 0;
  for (int p = 0; p < pieces; ++p) {
    const double t0 = breaks.size() >= 2 ? breaks[p] : 0.0;
    const double t1 = breaks.size() >= 2 ? breaks[p + 1] : trajectory.tf();
    for (int k = 0; k < per_piece; ++k) {
      if (p > 0 && k == 0) continue;  // the previous piece's end
      t[count] = t0 + (t1 - t0) * k / (per_piece - 1);
      restart[count] = p == 0 && k == 0 ? 0 : p > 0 && k == 1 ? 1 : -1;
      if (++count == kBatch) {
        flush(count);
        count = 0;
      }
    }
  }
  if (count > 0) flush(count);
  return pass;
}

// Whether the screen shows every limit clear of its active band by more than the margin.
// `margin`: the largest second difference over the limited quantities.
bool ScreenIsClear(const dynamics::Model& model, const Pass& screen,
                   const LimitCheckOptions& options, double* margin) {
  if (!screen.finite) return false;
  for (int i = 0; i < model.nv(); ++i) {
    const dynamics::JointLimits& l = model.limits[i];
    const double* d = &screen.curvature[3 * i];
    if (l.has_effort()) *margin = std::max(*margin, d[0]);
    if (l.has_velocity()) *margin = std::max(*margin, d[1]);
    if (l.has_lower() || l.has_upper()) *margin = std::max(*margin, d[2]);
    if (l.has_effort() && !(screen.torque[i] + d[0] < 1.0 - options.active_band)) return false;
    if (l.has_velocity() && !(screen.velocity[i] + d[1] < 1.0 - options.active_band)) {
      return false;
    }
    if ((l.has_lower() || l.has_upper()) && !(screen.position[i] + d[2] < -options.active_band)) {
      return false;
    }
  }
  return true;
}

// Samples per piece of the dense pass and of the screen (0: no screen).
void PassSizes(const std::vector<double>& breaks, const LimitCheckOptions& options, int* per_piece,
               int* screen_per_piece) {
  const int pieces = std::max(1, static_cast<int>(breaks.size()) - 1);
  *per_piece =
      std::max(options.samples_per_piece, (options.min_samples - 1 + pieces - 1) / pieces + 1);
  *screen_per_piece = 0;
  if (options.screen_stride > 1) {
    const int intervals = (*per_piece - 1 + options.screen_stride - 1) / options.screen_stride;
    if (intervals >= 2 && intervals < *per_piece - 1) *screen_per_piece = intervals + 1;
  }
}

// Whether a pass's peaks exceed a limit beyond the tolerance (or a sample is not finite).
bool PassViolates(const dynamics::Model& model, const Pass& pass,
                  const LimitCheckOptions& options) {
  if (!pass.finite) return true;
  for (int i = 0; i < model.nv(); ++i) {
    const dynamics::JointLimits& l = model.limits[i];
    if (l.has_effort() && pass.torque[i] > 1.0 + options.relative_tolerance) return true;
    if (l.has_velocity() && pass.velocity[i] > 1.0 + options.relative_tolerance) return true;
    if ((l.has_lower() || l.has_upper()) && pass.position[i] > options.position_tolerance_rad) {
      return true;
    }
  }
  return false;
}

}  // namespace

bool ScreenShowsViolation(const dynamics::Model& model, const Trajectory& trajectory,
                          const LimitCheckOptions& options) {
  const std::vector<double> breaks = trajectory.Breakpoints();
  int per_piece = 0, screen_per_piece = 0;
  PassSizes(breaks, options, &per_piece, &screen_per_piece);
  const Pass pass = RunPass(model, trajectory, breaks,
                            screen_per_piece > 0 ? screen_per_piece : per_piece, false);
  return PassViolates(model, pass, options);
}

LimitsReport CheckLimits(const dynamics::Model& model, const Trajectory& trajectory,
                         const LimitCheckOptions& options) {
  const int n = model.nv();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  LimitsReport report;
  report.checked = true;
  const std::vector<double> breaks = trajectory.Breakpoints();
  int per_piece = 0, screen_per_piece = 0;
  PassSizes(breaks, options, &per_piece, &screen_per_piece);
  std::optional<Pass> pass;
  if (screen_per_piece > 0) {
    pass = RunPass(model, trajectory, breaks, screen_per_piece, /*curvature=*/true);
    report.screened = ScreenIsClear(model, *pass, options, &report.screen_margin);
  }
  if (!report.screened) {
    report.screen_margin = 0.0;
    pass = RunPass(model, trajectory, breaks, per_piece, false);
  }
  const std::vector<double>& torque = pass->torque;
  const std::vector<double>& velocity = pass->velocity;
  const std::vector<double>& position = pass->position;
  const bool finite = pass->finite;
  report.samples = pass->samples;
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
