#include "ecotraj/experiments/reproduce/planning.h"

#include <algorithm>
#include <cmath>

#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/ocp/energy.h"

namespace ecotraj::experiments::reproduce {

learning::PlannerOptions StagePlannerOptions(const Settings& settings) {
  learning::PlannerOptions options;
  options.samples = settings.gp_samples;
  options.max_duration_s = 10.0;
  return options;
}

learning::Planner PlannerOn(const Context& context, const ModelChoice& model,
                            const learning::PlannerOptions& options) {
  if (model.regressor == Regressor::kGp) {
    return learning::Planner(context.robot.model, context.models.Gp(model.target), options);
  }
  return learning::Planner(
      context.robot.model,
      model.energy ? context.models.nn_energy : context.models.Ensemble(model.target), options);
}

learning::Planner PlannerOn(const Context& context, const ModelChoice& model) {
  return PlannerOn(context, model, StagePlannerOptions(context.settings));
}

PlanOutcome PlanOnce(const learning::Planner& planner, learning::PlannerWorkspace* ws,
                     const ocp::Task& task) {
  PlanOutcome o;
  if (planner.Plan(task, ws) != learning::PlanStatus::kOk) return o;
  const learning::PlanResult& r = ws->result;
  const auto energy = [&](int candidate) {
    return ocp::EvaluateEnergy(planner.model(),
                               *learning::CandidateTrajectory(planner, ws, candidate))
        .energy_j;
  };
  o.ok = true;
  o.plan_time_s = r.plan_time_s;
  o.boundary_error = r.boundary_error;
  o.uncertainty = r.uncertainty;
  o.best_energy = energy(r.best);
  o.returned_energy = r.returned == r.best ? o.best_energy : energy(r.returned);
  o.mean_energy = energy(0);
  o.score_error = std::max(std::abs(r.candidate_energy_j - o.best_energy) / std::abs(o.best_energy),
                           std::abs(r.energy_j - o.returned_energy) / std::abs(o.returned_energy));
  return o;
}

}  // namespace ecotraj::experiments::reproduce
