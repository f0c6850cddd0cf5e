#include "ecotraj/ocp/energy.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "ecotraj/dynamics/rnea_batch.h"
#include "ecotraj/ocp/bspline.h"

namespace ecotraj::ocp {
namespace {

constexpr int kGaussPoints = kEnergyGaussPoints;

struct GaussRule {
  std::vector<double> nodes, weights;
  GaussRule() { GaussLegendre01(kGaussPoints, &nodes, &weights); }
};

const GaussRule& Rule() {
  static const GaussRule rule;
  return rule;
}

}  // namespace

EnergyReport EvaluateEnergyFixed(const dynamics::Model& model, const Trajectory& trajectory,
                                 int intervals) {
  constexpr int kBatch = 128;  // nodes per batched inverse-dynamics call
  const int n = model.nv();
  dynamics::Data data(model);
  const dynamics::RneaBatch rnea(model);
  Eigen::MatrixXd q(n, kBatch), v(n, kBatch), a(n, kBatch), tau(n, kBatch), friction(n, kBatch);
  double t[kBatch], w[kBatch];
  const GaussRule& rule = Rule();
  const std::vector<double> breaks = trajectory.Breakpoints();
  const int pieces = static_cast<int>(breaks.size()) - 1;
  const int per_piece = std::max(1, (intervals + pieces - 1) / pieces);
  EnergyReport report;
  report.intervals = per_piece * pieces;
  int count = 0;
  auto flush = [&] {
    trajectory.EvaluateMany(t, count, q, v, a);
    rnea.Compute(count, q.data(), v.data(), a.data(), n, tau.data(), friction.data(), n, &data);
    for (int g = 0; g < count; ++g) {
      AccumulatePower(model, w[g], v.col(g), tau.col(g), friction.col(g), &report);
    }
    count = 0;
  };
  for (int p = 0; p < pieces; ++p) {
    const double h = (breaks[p + 1] - breaks[p]) / per_piece;
    for (int k = 0; k < per_piece; ++k) {
      for (int g = 0; g < kGaussPoints; ++g) {
        t[count] = breaks[p] + (k + rule.nodes[g]) * h;
        w[count] = rule.weights[g] * h;
        if (++count == kBatch) flush();
      }
    }
  }
  if (count > 0) flush();
  report.energy_j = report.joule_j + report.mechanical_j;
  return report;
}

void EnergyQuadrature(double t0, double t1, int intervals, Eigen::Ref<Eigen::VectorXd> t,
                      Eigen::Ref<Eigen::VectorXd> w) {
  const GaussRule& rule = Rule();
  const double h = (t1 - t0) / intervals;
  for (int k = 0; k < intervals; ++k) {
    for (int g = 0; g < kGaussPoints; ++g) {
      t(k * kGaussPoints + g) = t0 + (k + rule.nodes[g]) * h;
      w(k * kGaussPoints + g) = rule.weights[g] * h;
    }
  }
}

void AccumulatePower(const dynamics::Model& model, double w,
                     const Eigen::Ref<const Eigen::VectorXd>& v,
                     const Eigen::Ref<const Eigen::VectorXd>& u,
                     const Eigen::Ref<const Eigen::VectorXd>& tau_friction, EnergyReport* report) {
  double joule = 0.0, mech = 0.0, fric = 0.0;
  for (int i = 0; i < v.size(); ++i) {
    joule += model.actuators[i].r * u(i) * u(i);
    mech += v(i) * u(i);
    fric += v(i) * tau_friction(i);
  }
  report->joule_j += w * joule;
  report->mechanical_j += w * mech;
  report->friction_j += w * fric;
  report->peak_power_w = std::max(report->peak_power_w, std::abs(joule + mech));
}

bool EnergyOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (initial_intervals < 1) return fail("initial_intervals must be >= 1");
  if (max_intervals < initial_intervals) return fail("max_intervals must be >= initial_intervals");
  if (!(std::isfinite(relative_tolerance) && relative_tolerance > 0.0)) {
    return fail("relative_tolerance must be finite and > 0");
  }
  return true;
}

EnergyReport EvaluateEnergy(const dynamics::Model& model, const Trajectory& trajectory,
                            const EnergyOptions& options) {
  // Intervals are split evenly over the trajectory's smooth pieces (no interval straddles a knot).
  const int pieces = std::max(1, static_cast<int>(trajectory.Breakpoints().size()) - 1);
  int intervals = pieces * std::max(1, (options.initial_intervals + pieces - 1) / pieces);
  EnergyReport previous = EvaluateEnergyFixed(model, trajectory, intervals);
  while (2 * intervals <= options.max_intervals) {
    intervals *= 2;
    EnergyReport current = EvaluateEnergyFixed(model, trajectory, intervals);
    const double scale = std::max({std::abs(current.energy_j), current.joule_j, 1e-300});
    const bool ok =
        std::abs(current.energy_j - previous.energy_j) <= options.relative_tolerance * scale;
    previous = current;
    if (ok) {
      previous.converged = true;
      return previous;
    }
  }
  return previous;
}

}  // namespace ecotraj::ocp
