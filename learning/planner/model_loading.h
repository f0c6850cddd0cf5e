// Model files of either kind (nn_ensemble.h, gp_regressor.h), loaded by their "kind" field and
// validated, and the planner for whichever regressor a file holds.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/planner/planner.h"

namespace ecotraj::learning {

struct AnyModel {
  std::string kind;  ///< "nn-ensemble" or "svgp"
  std::shared_ptr<NnEnsemble> ensemble;
  std::shared_ptr<GpRegressor> gp;
  const std::string& robot() const { return ensemble ? ensemble->robot : gp->robot; }
  /// The robot files of the training data (empty when the file does not record them).
  const RobotFileHashes& robot_files() const {
    return ensemble ? ensemble->robot_files : gp->robot_files;
  }
  TargetKind target() const;
};

/// Throws ModelFileError naming the file and the problem.
AnyModel LoadAnyModel(const std::string& path);

/// Whether `robot` is the robot the model was trained for: its URDF and actuator files have the
/// hashes the model file records (those of the training dataset's identity,
/// ocp/dataset/identity.h), so e.g. the same joints with other masses do not match. Unknown
/// (std::nullopt) when the model records no robot files or the robot was not loaded from files;
/// otherwise `why` (if not null) gets which file differs when they do not match.
std::optional<bool> RobotMatchesModel(const AnyModel& model, const dynamics::Robot& robot,
                                      std::string* why = nullptr);

/// The planner for whichever regressor `regressor` holds (Planner's constructors: `model` must
/// outlive it; throws InvalidArgument as they do, and for an empty AnyModel).
Planner MakePlanner(const dynamics::Model& model, const AnyModel& regressor,
                    const PlannerOptions& options = {});
Planner MakePlanner(const dynamics::Model&& model, const AnyModel& regressor,
                    const PlannerOptions& options = {}) = delete;

}  // namespace ecotraj::learning
