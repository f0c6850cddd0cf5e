// Model files of either kind (nn_ensemble.h, gp_regressor.h), loaded by their "kind" field and
// validated, and the planner for whichever regressor a file holds.
#pragma once

#include <memory>
#include <string>

#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/planner/planner.h"

namespace ecotraj::learning {

struct AnyModel {
  std::string kind;  ///< "nn-ensemble" or "svgp"
  std::shared_ptr<NnEnsemble> ensemble;
  std::shared_ptr<GpRegressor> gp;
  const std::string& robot() const { return ensemble ? ensemble->robot : gp->robot; }
  TargetKind target() const;
};

/// Throws ModelFileError naming the file and the problem.
AnyModel LoadAnyModel(const std::string& path);

/// The planner for whichever regressor `regressor` holds (Planner's constructors: `model` must
/// outlive it; throws InvalidArgument as they do, and for an empty AnyModel).
Planner MakePlanner(const dynamics::Model& model, const AnyModel& regressor,
                    const PlannerOptions& options = {});
Planner MakePlanner(const dynamics::Model&& model, const AnyModel& regressor,
                    const PlannerOptions& options = {}) = delete;

}  // namespace ecotraj::learning
