// Planners on the context's models (context.h) and one plan of one task measured by the adaptive
// evaluator (ocp/energy.h).
#pragma once

#include "ecotraj/experiments/reproduce/context.h"
#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::experiments::reproduce {

enum class Regressor { kNnEnsemble, kGp };

/// One of the models, with the name the tables give it; energy: the energy-trained ensemble.
struct ModelChoice {
  const char* name;
  Regressor regressor;
  learning::TargetKind target;
  bool energy = false;
};
inline constexpr ModelChoice kResidualNn{"NN", Regressor::kNnEnsemble,
                                         learning::TargetKind::kResidual};
inline constexpr ModelChoice kNaiveNn{"naive NN", Regressor::kNnEnsemble,
                                      learning::TargetKind::kNaive};
inline constexpr ModelChoice kResidualGp{"GP", Regressor::kGp, learning::TargetKind::kResidual};
inline constexpr ModelChoice kNaiveGp{"naive GP", Regressor::kGp, learning::TargetKind::kNaive};
inline constexpr ModelChoice kEnergyNn{"NN energy-trained", Regressor::kNnEnsemble,
                                       learning::TargetKind::kResidual, true};

/// The options the stages plan with: the system's GP sample count (Settings::gp_samples) and
/// tasks up to 10 s; otherwise the shipped planner's (polished, no sampled output).
learning::PlannerOptions StagePlannerOptions(const Settings& settings);

/// A planner on one of the context's models; `context` must outlive it.
learning::Planner PlannerOn(const Context& context, const ModelChoice& model,
                            const learning::PlannerOptions& options);
/// With StagePlannerOptions.
learning::Planner PlannerOn(const Context& context, const ModelChoice& model);

/// One plan of one task: the candidates' energies by the adaptive evaluator, J.
struct PlanOutcome {
  double best_energy = 0;      ///< the best candidate (the paper's planner)
  double returned_energy = 0;  ///< what the planner returns (polished, PlannerOptions)
  double mean_energy = 0;      ///< the mean (candidate 0)
  double boundary_error = 0, plan_time_s = 0, uncertainty = 0;  ///< as in PlanResult
  double score_error = 0;  ///< |score - adaptive energy| / |adaptive energy|, worst of the two
  bool ok = false;         ///< false: the plan failed and the rest is zero
};

PlanOutcome PlanOnce(const learning::Planner& planner, learning::PlannerWorkspace* ws,
                     const ocp::Task& task);

}  // namespace ecotraj::experiments::reproduce
