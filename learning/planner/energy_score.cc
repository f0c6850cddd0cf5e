#include "ecotraj/learning/planner/energy_score.h"

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {

EnergyScoreWorkspace::EnergyScoreWorkspace(const dynamics::Model& model)
    : data(model), q(model.nv()), v(model.nv()), a(model.nv()), mv(model.nv()) {}

EnergyScore::EnergyScore(const dynamics::Model& model, int intervals) : model_(&model) {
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
  double energy = 0.0;
  for (int g = 0; g < nodes; ++g) {
    const ocp::Derivatives2 h = ocp::CubicBlend(nodes_(g));
    if (with_prior) {
      s.q = task.q0 + h.value * (task.qf - task.q0);
      s.v = (h.d1 / tf) * (task.qf - task.q0);
      s.a = (h.d2 / (tf * tf)) * (task.qf - task.q0);
    } else {
      s.q.setZero();
      s.v.setZero();
      s.a.setZero();
    }
    if (prediction != nullptr) {
      s.q += prediction->y.col(first + g);
      s.v += prediction->dy.col(first + g) / tf;
      s.a += prediction->ddy.col(first + g) / (tf * tf);
    }
    const Eigen::VectorXd& u = dynamics::Rnea(model, s.data, s.q, s.v, s.a);
    if (torques != nullptr) {
      torques->col(g) = u;
      velocities->col(g) = s.v;
    }
    double power = s.v.dot(s.data.tau_friction);
    for (int i = 0; i < n; ++i) power += model.actuators[i].r * u(i) * u(i);
    energy += weights_(g) * tf * power;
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
