#include "ecotraj/learning/planner/model_loading.h"

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/learning/model_file.h"

namespace ecotraj::learning {

TargetKind AnyModel::target() const {
  return ensemble ? ensemble->members.front().kind() : gp->kind;
}

AnyModel LoadAnyModel(const std::string& path) {
  AnyModel m;
  m.kind = model_file::Kind(path);
  if (m.kind == "nn-ensemble") {
    m.ensemble = std::make_shared<NnEnsemble>(LoadEnsemble(path));
  } else if (m.kind == "svgp") {
    m.gp = std::make_shared<GpRegressor>(LoadGp(path));
  } else {
    throw ModelFileError("model file '" + path + "' has the unknown kind '" + m.kind +
                         "' (this build reads nn-ensemble and svgp)");
  }
  return m;
}

Planner MakePlanner(const dynamics::Model& model, const AnyModel& regressor,
                    const PlannerOptions& options) {
  if (regressor.ensemble) return Planner(model, *regressor.ensemble, options);
  if (regressor.gp) return Planner(model, *regressor.gp, options);
  throw InvalidArgument("MakePlanner: the model holds no regressor");
}

}  // namespace ecotraj::learning
