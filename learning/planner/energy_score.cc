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
  s.q = task.qf - task.q0;  // the boundary difference (no allocation)
  const Eigen::VectorXd& dq = s.q;
  double energy = 0.0;
  for (int g0 = 0; g0 < nodes; g0 += EnergyScoreWorkspace::kChunk) {
    const int chunk = std::min(EnergyScoreWorkspace::kChunk, nodes - g0);
    for (int j = 0; j < chunk; ++j) {
      const int g = g0 + j;
      const ocp::Derivatives2 h = ocp::CubicBlend(nodes_(g));
      auto q = s.qs.col(j);
      auto v = s.vs.col(j);
      auto a = s.as.col(j);
      if (with_prior) {
        q = task.q0 + h.value * dq;
        v = (h.d1 / tf) * dq;
        a = (h.d2 / (tf * tf)) * dq;
      } else {
        q.setZero();
        v.setZero();
        a.setZero();
      }
      if (prediction != nullptr) {
        q += prediction->y.col(first + g);
        v += prediction->dy.col(first + g) / tf;
        a += prediction->ddy.col(first + g) / (tf * tf);
      }
    }
    rnea_.Compute(chunk, s.qs.data(), s.vs.data(), s.as.data(), n, s.taus.data(),
                  s.frictions.data(), n, &s.data);
    for (int j = 0; j < chunk; ++j) {
      const int g = g0 + j;
      const auto u = s.taus.col(j);
      if (torques != nullptr) {
        torques->col(g) = u;
        velocities->col(g) = s.vs.col(j);
      }
      double power = s.vs.col(j).dot(s.frictions.col(j));
      for (int i = 0; i < n; ++i) power += model.actuators[i].r * u(i) * u(i);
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
