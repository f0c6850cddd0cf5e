#include "ecotraj/ocp/dataset/meta_file.h"

#include <filesystem>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/ocp/dataset/dataset_error.h"
#include "ecotraj/ocp/dataset/meta_json.h"
#include "ecotraj/ocp/dataset/read_text.h"

namespace ecotraj::ocp {

std::string MetaFilePath(const std::string& dir) {
  return (std::filesystem::path(dir) / "meta.json").string();
}

void WriteMetaFile(const std::string& path, const DatasetConfig& config,
                   const dynamics::Robot& robot, const DatasetIdentity& identity,
                   const GridExpansion& tasks, const std::vector<TrajectoryRecord>& records) {
  int trajectories = 0, samples = 0, failed = 0;
  Json per_trajectory = Json::array(), failures = Json::array();
  for (const TrajectoryRecord& r : records) {
    per_trajectory.push_back(ToJson(r));
    if (r.ok()) {
      ++trajectories;
      samples += r.samples;
    } else {
      ++failed;
      failures.push_back({{"traj", r.traj}, {"failure", r.failure}});
    }
  }
  Json meta;
  meta["format"] = "ecotraj-dataset";
  meta["version"] = 1;
  meta["ecotraj_version"] = ECOTRAJ_VERSION_STRING;
  meta["system"] = config.system;
  meta["robot"] = {{"name", robot.name},
                   {"urdf", robot.urdf_path},
                   {"actuators", robot.actuator_path},
                   {"urdf_hash", identity.urdf_hash},
                   {"actuators_hash", identity.actuators_hash},
                   {"joints", robot.model.joint_names}};
  meta["identity"] = ToJson(identity);
  meta["config"] = Json::parse(config.text);
  meta["solver"] = {{"degree", config.oracle.degree},
                    {"segments", config.oracle.segments},
                    {"knot_grading", config.oracle.knot_grading},
                    {"quadrature_points", config.oracle.QuadraturePoints()},
                    {"max_iterations", config.oracle.max_iterations},
                    {"function_tolerance", config.oracle.function_tolerance},
                    {"max_terminal_position_error", config.max_terminal_position_error}};
  meta["counts"] = {{"trajectories", trajectories},
                    {"samples", samples},
                    {"failed", failed},
                    {"grid_pairs", tasks.pairs_considered},
                    {"filtered_by_requirements", tasks.pairs_filtered},
                    {"skipped_poses", static_cast<int>(tasks.skipped.size())}};
  meta["skipped"] = tasks.skipped;
  meta["failures"] = failures;
  meta["trajectories"] = per_trajectory;
  WriteFileAtomically(path, meta.dump(1) + "\n");
}

DatasetMeta ReadMetaFile(const std::string& path) {
  const std::string text = ReadText(path, "meta file");
  DatasetMeta meta;
  try {
    const Json j = Json::parse(text);
    if (j.at("format") != "ecotraj-dataset" || j.at("version") != 1) {
      throw DatasetError("format is not \"ecotraj-dataset\" version 1");
    }
    meta.system = j.at("system").get<std::string>();
    meta.robot = j.at("robot").at("name").get<std::string>();
    // The joint count sizes every row read from samples.csv: bounded as a robot's.
    const Json& joints = j.at("robot").at("joints");
    if (!joints.is_array() || joints.empty() ||
        joints.size() > static_cast<size_t>(dynamics::kMaxMovableJoints)) {
      throw DatasetError("robot.joints must list 1 to " +
                         std::to_string(dynamics::kMaxMovableJoints) + " joints");
    }
    meta.joints = joints.get<std::vector<std::string>>();
    meta.identity = IdentityFromJson(j.at("identity"));
    const Json& counts = j.at("counts");
    meta.trajectories = counts.at("trajectories").get<int>();
    meta.samples = counts.at("samples").get<int>();
    meta.failed = counts.at("failed").get<int>();
    for (const Json& entry : j.at("trajectories")) {
      meta.records.push_back(TrajectoryRecordFromJson(entry));
    }
  } catch (const std::exception& e) {
    throw DatasetError("'" + path + "' is not a dataset meta file: " + e.what());
  }
  return meta;
}

}  // namespace ecotraj::ocp
