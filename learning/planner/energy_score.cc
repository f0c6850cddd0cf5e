#include "ecotraj/learning/planner/energy_score.h"

#include <algorithm>

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {

EnergyScoreWorkspace::EnergyScoreWorkspace(const dynamics::Model& model)
    : data(model),
      q(model.nv()),
      v(model.nv()),
      a(model.nv()),
      mv(model.nv()),
      qs(model.nv(), kChunk),
      vs(model.nv(), kChunk),
      as(model.nv(), kChunk),
      taus(model.nv(), kChunk),
      frictions(model.nv(), kChunk) {}

EnergyScore::EnergyScore(const dynamics::Model& model, int intervals)
    : model_(&model), rnea_(model) {
  const int nodes = ocp::kEnergyGaussPoints * intervals;
  nodes_.resize(nodes);
  weights_.resize(nodes);
  ocp::EnergyQuadrature(0.0, 1.0, intervals, nodes_, weights_);
}

double EnergyScore::TaskPotential(const ocp::Task& task, EnergyScoreWorkspace* ws) const noexcept {
  return dynamics::PotentialEnergy(*model_, ws->data, task.qf) -
         dynamics::PotentialEnergy(*model_, ws->data, task.q0);
}

double EnergyScore::Score(const ocp::Task& task, double task_potential,
                          const Prediction* prediction, bool residual, EnergyScoreWorkspace* ws,
                          int first, Eigen::MatrixXd* torques,
                          Eigen::MatrixXd* velocities) const noexcept {
  EnergyScoreWorkspace& s = *ws;
  const dynamics::Model& model = *model_;
  const double tf = task.tf;
  const int n = model.nv();
  const int nodes = num_nodes();
  const bool with_prior = prediction == nullptr || residual;
  // Plain loops over the joints (n is small: Eigen's dynamic-size expressions cost more in
  // set-up than in arithmetic here).
  const double* q0 = task.q0.data();
  const double* qf = task.qf.data();
  const long ld = s.qs.rows();
  double energy = 0.0;
  for (int g0 = 0; g0 < nodes; g0 += EnergyScoreWorkspace::kChunk) {
    const int chunk = std::min(EnergyScoreWorkspace::kChunk, nodes - g0);
    for (int j = 0; j < chunk; ++j) {
      const int g = g0 + j;
      double* q = s.qs.data() + j * ld;
      double* v = s.vs.data() + j * ld;
      double* a = s.as.data() + j * ld;
      if (with_prior) {
        const ocp::Derivatives2 h = ocp::CubicBlend(nodes_(g));
        const double hv = h.d1 / tf, ha = h.d2 / (tf * tf);
        for (int i = 0; i < n; ++i) {
          const double d = qf[i] - q0[i];
          q[i] = q0[i] + h.value * d;
          v[i] = hv * d;
          a[i] = ha * d;
        }
      } else {
        std::fill_n(q, n, 0.0);
        std::fill_n(v, n, 0.0);
        std::fill_n(a, n, 0.0);
      }
      if (prediction != nullptr) {
        const double* y = prediction->y.col(first + g).data();
        const double* dy = prediction->dy.col(first + g).data();
        const double* ddy = prediction->ddy.col(first + g).data();
        for (int i = 0; i < n; ++i) {
          q[i] += y[i];
          v[i] += dy[i] / tf;
          a[i] += ddy[i] / (tf * tf);
        }
      }
    }
    rnea_.Compute(chunk, s.qs.data(), s.vs.data(), s.as.data(), n, s.taus.data(),
                  s.frictions.data(), n, &s.data);
    for (int j = 0; j < chunk; ++j) {
      const int g = g0 + j;
      const double* u = s.taus.data() + j * ld;
      const double* v = s.vs.data() + j * ld;
      const double* friction = s.frictions.data() + j * ld;
      if (torques != nullptr) {
        std::copy_n(u, n, torques->col(g).data());
        std::copy_n(v, n, velocities->col(g).data());
      }
      double power = 0.0;
      for (int i = 0; i < n; ++i) power += v[i] * friction[i] + model.actuators[i].r * u[i] * u[i];
      energy += weights_(g) * tf * power;
    }
  }
  if (!with_prior) {
    // The naive models do not start or end at q0, qf, nor at rest.
    for (int k = 0; k < 2; ++k) {
      s.q = prediction->y.col(first + nodes + k);
      s.v = prediction->dy.col(first + nodes + k) / tf;
      s.mv.noalias() = dynamics::ComputeMassMatrix(model, s.data, s.q) * s.v;
      const double end = 0.5 * s.v.dot(s.mv) + dynamics::PotentialEnergy(model, s.data, s.q);
      energy += k == 0 ? -end : end;
    }
  } else {
    energy += task_potential;
  }
  return energy;
}

}  // namespace ecotraj::learning
