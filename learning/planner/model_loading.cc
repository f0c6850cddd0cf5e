#include "ecotraj/learning/planner/model_loading.h"

#include <fstream>
#include <sstream>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/base/hash.h"
#include "ecotraj/learning/model_file.h"

namespace ecotraj::learning {
namespace {

// HashBytes of the file at `path` ("" for no path); throws ModelFileError when it cannot be read.
std::string HashFile(const std::string& path) {
  if (path.empty()) return "";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelFileError("cannot read the robot file '" + path + "' to compare it");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return HashBytes(bytes.str());
}

}  // namespace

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

std::optional<bool> RobotMatchesModel(const AnyModel& model, const dynamics::Robot& robot,
                                      std::string* why) {
  const RobotFileHashes& recorded = model.robot_files();
  if (!recorded.known() || robot.urdf_path.empty()) return std::nullopt;
  const bool urdf = HashFile(robot.urdf_path) != recorded.urdf_hash;
  const bool actuators = HashFile(robot.actuator_path) != recorded.actuators_hash;
  if (why) {
    const std::string u = "its URDF '" + robot.urdf_path + "'",
                      a = "its actuator file '" + robot.actuator_path + "'";
    *why = urdf && actuators ? u + " and " + a + " differ from those of the training data"
           : urdf            ? u + " differs from the training data's"
           : actuators       ? a + " differs from the training data's"
                             : "";
  }
  return !urdf && !actuators;
}

Planner MakePlanner(const dynamics::Model& model, const AnyModel& regressor,
                    const PlannerOptions& options) {
  if (regressor.ensemble) return Planner(model, *regressor.ensemble, options);
  if (regressor.gp) return Planner(model, *regressor.gp, options);
  throw InvalidArgument("MakePlanner: the model holds no regressor");
}

}  // namespace ecotraj::learning
