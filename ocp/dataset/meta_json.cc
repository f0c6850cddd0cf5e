#include "ecotraj/ocp/dataset/meta_json.h"

#include <limits>
#include <vector>

namespace ecotraj::ocp {
namespace {

std::vector<double> ToStd(const Eigen::VectorXd& x) { return {x.data(), x.data() + x.size()}; }

Eigen::VectorXd ToEigen(const Json& j) {
  const std::vector<double> x = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
}

// JSON has no NaN or infinity: nlohmann writes them as null.
double Real(const Json& j) {
  return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
}

}  // namespace

Json ToJson(const TrajectoryRecord& r) {
  Json m;
  m["traj"] = r.traj;
  m["q0"] = ToStd(r.task.q0);
  m["qf"] = ToStd(r.task.qf);
  m["tf"] = r.task.tf;
  if (r.start_coordinates.size() > 0 || r.goal_coordinates.size() > 0) {
    m["x0"] = ToStd(r.start_coordinates);
    m["xf"] = ToStd(r.goal_coordinates);
  }
  if (r.solved) {
    m["status"] = r.status;
    m["iterations"] = r.iterations;
    m["energy_j"] = r.energy_j;
    m["prior_energy_j"] = r.prior_energy_j;
    const Verification& v = r.verification;
    m["verification"] = {{"integrated", v.integrated},
                         {"terminal_position_error", v.terminal_position_error},
                         {"terminal_velocity_error", v.terminal_velocity_error},
                         {"max_deviation", v.max_deviation},
                         {"energy_j", v.energy_j}};
  }
  if (!r.ok()) {
    m["failure"] = r.failure;
  } else {
    m["samples"] = r.samples;
  }
  return m;
}

TrajectoryRecord TrajectoryRecordFromJson(const Json& m) {
  TrajectoryRecord r;
  r.traj = m.at("traj").get<int>();
  r.task.q0 = ToEigen(m.at("q0"));
  r.task.qf = ToEigen(m.at("qf"));
  r.task.tf = m.at("tf").get<double>();
  if (m.contains("x0") || m.contains("xf")) {
    r.start_coordinates = ToEigen(m.at("x0"));
    r.goal_coordinates = ToEigen(m.at("xf"));
  }
  r.solved = m.contains("status");
  if (r.solved) {
    r.status = m.at("status").get<std::string>();
    r.iterations = m.at("iterations").get<int>();
    r.energy_j = Real(m.at("energy_j"));
    r.prior_energy_j = Real(m.at("prior_energy_j"));
    const Json& v = m.at("verification");
    r.verification.integrated = v.at("integrated").get<bool>();
    r.verification.terminal_position_error = Real(v.at("terminal_position_error"));
    r.verification.terminal_velocity_error = Real(v.at("terminal_velocity_error"));
    r.verification.max_deviation = Real(v.at("max_deviation"));
    r.verification.energy_j = Real(v.at("energy_j"));
  }
  if (m.contains("failure")) {
    r.failure = m.at("failure").get<std::string>();
  } else {
    r.samples = m.at("samples").get<int>();
  }
  return r;
}

Json ToJson(const DatasetIdentity& id) {
  Json j;
  j["config_hash"] = id.config_hash;
  j["urdf_hash"] = id.urdf_hash;
  j["actuators_hash"] = id.actuators_hash;
  j["tasks"] = id.tasks;
  j["tasks_hash"] = id.tasks_hash;
  return j;
}

DatasetIdentity IdentityFromJson(const Json& j) {
  DatasetIdentity id;
  id.config_hash = j.at("config_hash").get<std::string>();
  id.urdf_hash = j.at("urdf_hash").get<std::string>();
  id.actuators_hash = j.at("actuators_hash").get<std::string>();
  id.tasks = j.at("tasks").get<int>();
  id.tasks_hash = j.at("tasks_hash").get<std::string>();
  return id;
}

}  // namespace ecotraj::ocp
