#include "ecotraj/ocp/dataset.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/base/hash.h"
#include "ecotraj/dynamics/base/install_paths.h"
#include "ecotraj/dynamics/base/parallel_for.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/ur_kinematics.h"

namespace ecotraj::ocp {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr const char* kFormat = "ecotraj-dataset-config";
constexpr const char* kPartialDir = ".partial";

std::string ReadText(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DatasetError(std::string("cannot open ") + what + " '" + path + "'");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// A number, or a string "[-][k*]pi[/d]" such as "pi/4", "-3*pi/4".
double ParseNumber(const Json& j, const std::string& where) {
  if (j.is_number()) {
    const double x = j.get<double>();
    if (!std::isfinite(x)) throw DatasetError(where + " is not finite");
    return x;
  }
  if (j.is_string()) {
    std::string s = j.get<std::string>();
    s.erase(std::remove(s.begin(), s.end(), ' '), s.end());
    double sign = 1.0;
    if (!s.empty() && s[0] == '-') {
      sign = -1.0;
      s = s.substr(1);
    }
    double k = 1.0, d = 1.0;
    const size_t pi = s.find("pi");
    if (pi != std::string::npos) {
      try {
        if (pi > 0) {
          if (s[pi - 1] != '*') throw InvalidArgument("no *");
          k = std::stod(s.substr(0, pi - 1));
        }
        const std::string rest = s.substr(pi + 2);
        if (!rest.empty()) {
          if (rest[0] != '/') throw InvalidArgument("no /");
          d = std::stod(rest.substr(1));
        }
        if (d == 0.0) throw InvalidArgument("zero");
        return sign * k * M_PI / d;
      } catch (const std::exception&) {
      }
    }
  }
  throw DatasetError(where + " must be a number or an expression like \"-3*pi/4\"");
}

GridAxis ParseAxis(const Json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("range") || !j["range"].is_array() || j["range"].size() != 2) {
    throw DatasetError(where + " must be {\"range\": [lo, hi], \"samples\": N}");
  }
  GridAxis axis;
  axis.lo = ParseNumber(j["range"][0], where + ".range[0]");
  axis.hi = ParseNumber(j["range"][1], where + ".range[1]");
  if (!j.contains("samples") || !j["samples"].is_number_integer() || j["samples"].get<int>() < 1) {
    throw DatasetError(where + ".samples must be an integer >= 1");
  }
  axis.samples = j["samples"].get<int>();
  if (axis.samples > 1 && axis.lo == axis.hi) {
    throw DatasetError(where + " has " + std::to_string(axis.samples) +
                       " samples of an empty range");
  }
  return axis;
}

void CheckKeys(const Json& j, const std::set<std::string>& allowed, const std::string& where) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!allowed.count(it.key())) throw DatasetError(where + ": unknown key '" + it.key() + "'");
  }
}

EvaluationSetConfig ParseEvaluation(const Json& j, const std::string& where, bool outside) {
  CheckKeys(j, {"count", "seed", "margin", "tf_margin_s"}, where);
  EvaluationSetConfig set;
  set.outside = outside;
  if (!j.contains("count") || !j["count"].is_number_integer() || j["count"].get<int>() < 0) {
    throw DatasetError(where + ".count must be an integer >= 0");
  }
  set.count = j["count"].get<int>();
  set.seed = j.value("seed", 0u);
  if (j.contains("margin")) set.margin = ParseNumber(j["margin"], where + ".margin");
  if (j.contains("tf_margin_s"))
    set.tf_margin = ParseNumber(j["tf_margin_s"], where + ".tf_margin_s");
  if (set.margin < 0.0 || set.tf_margin < 0.0) throw DatasetError(where + ": margins must be >= 0");
  if (outside && set.count > 0 && set.margin <= 0.0) {
    throw DatasetError(where + ": an outside set needs margin > 0");
  }
  return set;
}

// Cartesian grids: poses of the tool in the root frame -> DH frames of the UR IK.
struct UrFrames {
  dynamics::UrGeometry geometry;
  Eigen::Isometry3d root_from_dh0 = Eigen::Isometry3d::Identity();
};

UrFrames MakeUrFrames(const DatasetConfig& config, const dynamics::Robot& robot) {
  if (config.ur_geometry != "ur5e") {
    throw DatasetError(config.source + ": unknown ur_geometry '" + config.ur_geometry +
                       "' (known: ur5e)");
  }
  if (robot.model.nv() != 6) {
    throw DatasetError(config.source + ": a cartesian grid needs a 6-joint UR arm, the " +
                       robot.name + " has " + std::to_string(robot.model.nv()) + " joints");
  }
  UrFrames frames;
  frames.geometry = dynamics::UrGeometry::Ur5e();
  dynamics::Data data(robot.model);
  auto tool = [&](const Eigen::Matrix<double, 6, 1>& q) {
    dynamics::ForwardKinematics(robot.model, data, Eigen::VectorXd(q));
    return dynamics::ToolPose(robot.model, data);
  };
  const Eigen::Matrix<double, 6, 1> zero = Eigen::Matrix<double, 6, 1>::Zero();
  frames.root_from_dh0 =
      tool(zero) * dynamics::UrForwardKinematics(frames.geometry, zero).inverse();
  // The model must be that geometry: check at a second configuration.
  Eigen::Matrix<double, 6, 1> q;
  q << 0.3, -1.1, 0.9, -0.7, 1.2, 0.4;
  const Eigen::Isometry3d expected =
      frames.root_from_dh0 * dynamics::UrForwardKinematics(frames.geometry, q);
  if ((tool(q).matrix() - expected.matrix()).cwiseAbs().maxCoeff() > 1e-9) {
    throw DatasetError(config.source + ": the " + robot.name + "'s kinematics are not the " +
                       config.ur_geometry + " DH geometry (tool pose mismatch)");
  }
  return frames;
}

Eigen::Isometry3d PoseAt(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(rpy(2), Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(rpy(1), Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(rpy(0), Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = xyz;
  return pose;
}

// Joint configuration for grid coordinates (joint angles, or a Cartesian position via IK).
// Returns false with a reason when the pose is unreachable or out of the joint limits.
class CoordinateMap {
 public:
  CoordinateMap(const DatasetConfig& config, const dynamics::Robot& robot)
      : config_(config), robot_(robot) {
    if (config.cartesian) {
      frames_ = MakeUrFrames(config, robot);
      const auto branch = dynamics::UrIkBranch::Parse(config.ik_branch);
      if (!branch) {
        throw DatasetError(config.source + ": unknown IK branch '" + config.ik_branch +
                           "' (e.g. right-down-noflip, righty-below-noflip)");
      }
      branch_ = *branch;
    }
  }

  bool ToJoints(const Eigen::VectorXd& coordinates, Eigen::VectorXd* q, std::string* why) const {
    if (!config_.cartesian) {
      *q = coordinates;
    } else {
      const Eigen::Isometry3d target =
          frames_.root_from_dh0.inverse() * PoseAt(coordinates, config_.orientation_rpy);
      Eigen::Matrix<double, 6, 1> sol;
      const auto status = dynamics::UrInverseKinematics(frames_.geometry, target, branch_, &sol);
      if (status != dynamics::UrIkStatus::kOk) {
        std::ostringstream os;
        os << "pose (" << coordinates.transpose() << ") m is unreachable on branch "
           << branch_.Name();
        *why = os.str();
        return false;
      }
      *q = sol;
    }
    for (int i = 0; i < robot_.model.nv(); ++i) {
      const auto& l = robot_.model.limits[i];
      if ((*q)(i) < l.lower || (*q)(i) > l.upper) {
        std::ostringstream os;
        os << "coordinates (" << coordinates.transpose() << ") give " << robot_.model.joint_names[i]
           << " = " << (*q)(i) << " outside its limits";
        *why = os.str();
        return false;
      }
    }
    return true;
  }

  /// Tool position for joint angles (cartesian grids), for checks.
  Eigen::Vector3d ToolPosition(const Eigen::VectorXd& q) const {
    dynamics::Data data(robot_.model);
    dynamics::ForwardKinematics(robot_.model, data, q);
    return dynamics::ToolPose(robot_.model, data).translation();
  }

 private:
  const DatasetConfig& config_;
  const dynamics::Robot& robot_;
  UrFrames frames_;
  dynamics::UrIkBranch branch_;
};

std::vector<Eigen::VectorXd> Product(const std::vector<GridAxis>& axes) {
  std::vector<Eigen::VectorXd> out(1, Eigen::VectorXd(axes.size()));
  for (size_t a = 0; a < axes.size(); ++a) {
    std::vector<Eigen::VectorXd> next;
    for (const Eigen::VectorXd& partial : out) {
      for (double x : axes[a].Values()) {
        Eigen::VectorXd p = partial;
        p(a) = x;
        next.push_back(p);
      }
    }
    out.swap(next);
  }
  return out;
}

bool AllHold(const std::vector<Requirement>& requirements, const Eigen::VectorXd& start,
             const Eigen::VectorXd& goal) {
  for (const Requirement& r : requirements) {
    if (!r.Holds(start, goal)) return false;
  }
  return true;
}

// ---- per-trajectory results ----

struct TrajectoryResult {
  int index = 0;
  bool ok = false;
  std::string failure;
  Json meta;         // per-trajectory entry of meta.json
  std::string rows;  // samples.csv rows
  int samples = 0;
};

std::string PartialPath(const std::string& dir, int index, const char* ext) {
  char name[64];
  std::snprintf(name, sizeof name, "traj_%06d.%s", index, ext);
  return (fs::path(dir) / kPartialDir / name).string();
}

std::string Header(int n) {
  std::ostringstream os;
  os << "traj,xi,t,tf";
  for (const char* name : {"q0", "qf", "q", "prior", "residual"}) {
    for (int i = 1; i <= n; ++i) os << "," << name << "_" << i;
  }
  os << "\n";
  return os.str();
}

std::vector<double> ToStd(const Eigen::VectorXd& x) { return {x.data(), x.data() + x.size()}; }

TrajectoryResult SolveOne(const DatasetConfig& config, const dynamics::Robot& robot,
                          const MinEnergyOracle& oracle, const GridTask& grid_task) {
  TrajectoryResult result;
  result.index = grid_task.index;
  const Task& task = grid_task.task;
  const int n = robot.model.nv();
  Json& m = result.meta;
  m["traj"] = grid_task.index;
  m["q0"] = ToStd(task.q0);
  m["qf"] = ToStd(task.qf);
  m["tf"] = task.tf;
  if (config.cartesian) {
    m["x0"] = ToStd(grid_task.start_coordinates);
    m["xf"] = ToStd(grid_task.goal_coordinates);
  }
  OracleSolution s;
  try {
    s = oracle.Solve(task);
  } catch (const std::exception& e) {
    result.failure = std::string("refused: ") + e.what();
    m["failure"] = result.failure;
    return result;
  }
  m["status"] = StatusName(s.status);
  m["iterations"] = s.iterations;
  m["energy_j"] = s.energy.energy_j;
  m["prior_energy_j"] = s.prior_energy.energy_j;
  m["verification"] = {{"integrated", s.verification.integrated},
                       {"terminal_position_error", s.verification.terminal_position_error},
                       {"terminal_velocity_error", s.verification.terminal_velocity_error},
                       {"max_deviation", s.verification.max_deviation},
                       {"energy_j", s.verification.energy_j}};
  if (!s.converged()) {
    result.failure = std::string("oracle ") + StatusName(s.status) + ": " + s.message;
  } else if (!s.verification.integrated) {
    result.failure = "verification failed: " + s.verification.message;
  } else if (!(s.verification.terminal_position_error <= config.max_terminal_position_error)) {
    result.failure = "verification terminal position error " +
                     FormatExact(s.verification.terminal_position_error) + " rad > " +
                     FormatExact(config.max_terminal_position_error);
  }
  if (!result.failure.empty()) {
    m["failure"] = result.failure;
    return result;
  }
  // Samples at the config's rate, t = tf included.
  const double rate = config.sample_rate_hz;
  const int steps = std::max(1, static_cast<int>(std::ceil(task.tf * rate - 1e-9)));
  std::ostringstream os;
  Eigen::VectorXd r(n), dr(n), ddr(n), p(n), pv(n), pa(n);
  for (int k = 0; k <= steps; ++k) {
    const double t = k == steps ? task.tf : k / rate;
    const double xi = k == steps ? 1.0 : t / task.tf;
    s.trajectory->EvaluateResidual(xi, r, dr, ddr);
    s.trajectory->prior().Evaluate(t, p, pv, pa);
    os << grid_task.index << "," << FormatExact(xi) << "," << FormatExact(t) << ","
       << FormatExact(task.tf);
    for (int i = 0; i < n; ++i) os << "," << FormatExact(task.q0(i));
    for (int i = 0; i < n; ++i) os << "," << FormatExact(task.qf(i));
    for (int i = 0; i < n; ++i) os << "," << FormatExact(p(i) + r(i));
    for (int i = 0; i < n; ++i) os << "," << FormatExact(p(i));
    for (int i = 0; i < n; ++i) os << "," << FormatExact(r(i));
    os << "\n";
  }
  result.ok = true;
  result.rows = os.str();
  result.samples = steps + 1;
  m["samples"] = result.samples;
  return result;
}

void WritePartial(const std::string& dir, const TrajectoryResult& r) {
  // Rows first, then the entry: the entry's presence marks the trajectory as finished.
  if (r.ok) WriteFileAtomically(PartialPath(dir, r.index, "csv"), r.rows);
  Json entry = r.meta;
  entry["ok"] = r.ok;
  WriteFileAtomically(PartialPath(dir, r.index, "json"), entry.dump() + "\n");
}

// Reads a finished trajectory from the partial store; false when absent. A corrupted entry is
// reported through `warning` and treated as absent (the trajectory is recomputed).
bool ReadPartial(const std::string& dir, int index, int n, TrajectoryResult* r,
                 std::string* warning) {
  const std::string json_path = PartialPath(dir, index, "json");
  if (!fs::exists(json_path)) return false;
  try {
    const Json entry = Json::parse(ReadText(json_path, "partial file"));
    if (!entry.is_object() || !entry.contains("ok") || !entry.contains("traj") ||
        entry["traj"].get<int>() != index) {
      throw DatasetError("missing fields");
    }
    r->index = index;
    r->ok = entry["ok"].get<bool>();
    r->meta = entry;
    r->meta.erase("ok");
    if (r->ok) {
      r->rows = ReadText(PartialPath(dir, index, "csv"), "partial file");
      const int expected = entry.at("samples").get<int>();
      const int lines = static_cast<int>(std::count(r->rows.begin(), r->rows.end(), '\n'));
      if (lines != expected || r->rows.empty() || r->rows.back() != '\n') {
        throw DatasetError("has " + std::to_string(lines) + " rows, expected " +
                           std::to_string(expected));
      }
      // Every row has the header's column count.
      const size_t columns = 4 + 5 * static_cast<size_t>(n);
      std::istringstream in(r->rows);
      for (std::string line; std::getline(in, line);) {
        if (static_cast<size_t>(std::count(line.begin(), line.end(), ',')) + 1 != columns) {
          throw DatasetError("has a row with the wrong number of columns");
        }
        // Every field is a finite number.
        const char* p = line.c_str();
        for (size_t c = 0; c < columns; ++c) {
          char* end = nullptr;
          const double x = std::strtod(p, &end);
          if (end == p || !std::isfinite(x) || (*end != ',' && *end != '\0')) {
            throw DatasetError("has a field that is not a finite number");
          }
          p = *end == ',' ? end + 1 : end;
        }
      }
      r->samples = expected;
    } else {
      r->failure = entry.value("failure", std::string("failed"));
    }
    return true;
  } catch (const std::exception& e) {
    *warning = "partial file for trajectory " + std::to_string(index) + " in '" +
               (fs::path(dir) / kPartialDir).string() + "' is corrupted (" + e.what() +
               "); recomputing it";
    return false;
  }
}

Json ConfigIdentity(const DatasetConfig& config, const dynamics::Robot& robot,
                    const GridExpansion& tasks) {
  Json id;
  id["config_hash"] = HashBytes(config.text);
  id["urdf_hash"] = robot.urdf_path.empty() ? "" : HashBytes(ReadText(robot.urdf_path, "URDF"));
  id["actuators_hash"] =
      robot.actuator_path.empty() ? "" : HashBytes(ReadText(robot.actuator_path, "actuator file"));
  id["tasks"] = static_cast<int>(tasks.tasks.size());
  std::ostringstream all;
  for (const GridTask& t : tasks.tasks) {
    all << t.index << ":" << t.task.tf;
    for (int i = 0; i < t.task.q0.size(); ++i)
      all << "," << FormatExact(t.task.q0(i)) << "," << FormatExact(t.task.qf(i));
    all << ";";
  }
  id["tasks_hash"] = HashBytes(all.str());
  return id;
}

}  // namespace

std::vector<double> GridAxis::Values() const {
  std::vector<double> out(samples);
  for (int k = 0; k < samples; ++k) {
    out[k] = samples == 1 ? lo : lo + (hi - lo) * k / (samples - 1.0);
  }
  if (samples > 1) out.back() = hi;
  return out;
}

bool Requirement::Holds(const Eigen::VectorXd& start, const Eigen::VectorXd& goal) const {
  // Strict comparisons with a tolerance, so grid values that are equal up to rounding (such as
  // -pi/4 + pi/6 and -pi/4 + pi/3 in absolute value) compare equal.
  auto greater = [](double a, double b) {
    return a > b + 1e-9 * std::max({1.0, std::abs(a), std::abs(b)});
  };
  if (type == "abs_goal_greater") return greater(std::abs(goal(index)), std::abs(start(index)));
  if (type == "min_abs_delta") return greater(std::abs(goal(index) - start(index)), value);
  if (type == "not_equal") return greater(std::abs(goal(index) - start(index)), 0.0);
  if (type == "increase") return greater(goal(index) - start(index), value);
  if (type == "min_l1_delta") return greater((goal - start).cwiseAbs().sum(), value);
  return false;
}

DatasetConfig ParseDatasetConfig(const std::string& json_text, const std::string& source) {
  Json j;
  try {
    j = Json::parse(json_text);
  } catch (const Json::parse_error& e) {
    throw DatasetError("dataset config '" + source + "' is not valid JSON: " + e.what());
  }
  const std::string where = "dataset config '" + source + "'";
  if (!j.is_object()) throw DatasetError(where + ": top level must be an object");
  CheckKeys(j,
            {"format", "version", "comment", "system", "robot", "sample_rate_hz", "tf_s", "space",
             "start", "goal", "ik_branch", "ur_geometry", "orientation_rpy", "requirements",
             "oracle", "max_terminal_position_error", "evaluation"},
            where);
  if (j.value("format", "") != kFormat) {
    throw DatasetError(where + ": \"format\" must be \"" + kFormat + "\"");
  }
  if (j.value("version", 0) != 1) throw DatasetError(where + ": unsupported \"version\" (reads 1)");
  DatasetConfig c;
  c.source = source;
  c.text = json_text;
  for (const char* key : {"system", "robot"}) {
    if (!j.contains(key) || !j[key].is_string() || j[key].get<std::string>().empty()) {
      throw DatasetError(where + ": \"" + key + "\" must be a non-empty string");
    }
  }
  c.system = j["system"];
  c.robot = j["robot"];
  if (j.contains("sample_rate_hz"))
    c.sample_rate_hz = ParseNumber(j["sample_rate_hz"], where + ".sample_rate_hz");
  if (!(c.sample_rate_hz > 0.0)) throw DatasetError(where + ": sample_rate_hz must be > 0");
  if (!j.contains("tf_s")) throw DatasetError(where + ": \"tf_s\" is missing");
  c.tf = ParseAxis(j["tf_s"], where + ".tf_s");
  if (!(c.tf.lo > 0.0) || !(c.tf.hi > 0.0)) throw DatasetError(where + ": tf_s must be > 0");
  const std::string space = j.value("space", "joint");
  if (space != "joint" && space != "cartesian") {
    throw DatasetError(where + ": \"space\" must be \"joint\" or \"cartesian\"");
  }
  c.cartesian = space == "cartesian";
  for (const char* key : {"start", "goal"}) {
    if (!j.contains(key) || !j[key].is_array() || j[key].empty()) {
      throw DatasetError(where + ": \"" + key + "\" must be a non-empty array of axes");
    }
    std::vector<GridAxis>& axes = std::string(key) == "start" ? c.start : c.goal;
    for (size_t a = 0; a < j[key].size(); ++a) {
      axes.push_back(ParseAxis(j[key][a], where + "." + key + "[" + std::to_string(a) + "]"));
    }
  }
  if (c.start.size() != c.goal.size()) {
    throw DatasetError(where + ": start has " + std::to_string(c.start.size()) +
                       " axes and goal has " + std::to_string(c.goal.size()));
  }
  if (c.cartesian) {
    if (c.start.size() != 3) throw DatasetError(where + ": a cartesian grid has 3 axes (x, y, z)");
    if (!j.contains("ik_branch") || !j["ik_branch"].is_string()) {
      throw DatasetError(where + ": a cartesian grid needs \"ik_branch\"");
    }
    c.ik_branch = j["ik_branch"];
    if (!dynamics::UrIkBranch::Parse(c.ik_branch)) {
      throw DatasetError(where + ": unknown IK branch '" + c.ik_branch +
                         "' (e.g. right-down-noflip, righty-below-noflip)");
    }
    c.ur_geometry = j.value("ur_geometry", "ur5e");
    if (j.contains("orientation_rpy")) {
      const Json& r = j["orientation_rpy"];
      if (!r.is_array() || r.size() != 3)
        throw DatasetError(where + ": orientation_rpy needs 3 angles");
      for (int k = 0; k < 3; ++k) {
        c.orientation_rpy(k) =
            ParseNumber(r[k], where + ".orientation_rpy[" + std::to_string(k) + "]");
      }
    }
  }
  static const std::set<std::string> kTypes = {"abs_goal_greater", "min_abs_delta", "not_equal",
                                               "increase", "min_l1_delta"};
  for (const Json& r : j.value("requirements", Json::array())) {
    const std::string rw = where + ": requirement " + r.dump();
    if (!r.is_object() || !r.contains("type") || !kTypes.count(r["type"].get<std::string>())) {
      throw DatasetError(rw +
                         " has no known \"type\" (abs_goal_greater, min_abs_delta, "
                         "not_equal, increase, min_l1_delta)");
    }
    CheckKeys(r, {"type", "index", "value"}, rw);
    Requirement req;
    req.type = r["type"];
    req.index = r.value("index", 0);
    if (req.index < 0 || req.index >= static_cast<int>(c.start.size())) {
      throw DatasetError(rw + ": index out of range");
    }
    if (r.contains("value")) req.value = ParseNumber(r["value"], rw + ".value");
    c.requirements.push_back(req);
  }
  if (j.contains("oracle")) {
    const Json& o = j["oracle"];
    CheckKeys(o, {"degree", "segments", "knot_grading", "max_iterations", "function_tolerance"},
              where + ".oracle");
    c.oracle.degree = o.value("degree", c.oracle.degree);
    c.oracle.segments = o.value("segments", c.oracle.segments);
    c.oracle.knot_grading = o.value("knot_grading", c.oracle.knot_grading);
    c.oracle.max_iterations = o.value("max_iterations", c.oracle.max_iterations);
    c.oracle.function_tolerance = o.value("function_tolerance", c.oracle.function_tolerance);
  }
  std::string why;
  if (!c.oracle.IsValid(&why)) throw DatasetError(where + ": " + why);
  if (j.contains("max_terminal_position_error")) {
    c.max_terminal_position_error =
        ParseNumber(j["max_terminal_position_error"], where + ".max_terminal_position_error");
  }
  if (j.contains("evaluation")) {
    const Json& e = j["evaluation"];
    CheckKeys(e, {"inside", "outside"}, where + ".evaluation");
    if (e.contains("inside"))
      c.inside = ParseEvaluation(e["inside"], where + ".evaluation.inside", false);
    if (e.contains("outside")) {
      c.outside = ParseEvaluation(e["outside"], where + ".evaluation.outside", true);
    }
  }
  return c;
}

std::string DatasetConfigDirectory() { return DataDirectory("ECOTRAJ_DATASETS_DIR", "datasets"); }

DatasetConfig ReadDatasetConfig(const std::string& path) {
  DatasetConfig c = ParseDatasetConfig(ReadText(path, "dataset config"), path);
  // A robot given as a relative path is relative to the config file.
  if (c.robot.find('/') != std::string::npos && fs::path(c.robot).is_relative()) {
    c.robot = (fs::path(path).parent_path() / c.robot).string();
  }
  return c;
}

GridExpansion ExpandGrid(const DatasetConfig& config, const dynamics::Robot& robot) {
  if (!config.cartesian && static_cast<int>(config.start.size()) != robot.model.nv()) {
    throw DatasetError(config.source + ": the joint grid has " +
                       std::to_string(config.start.size()) + " axes, the " + robot.name + " has " +
                       std::to_string(robot.model.nv()) + " joints");
  }
  const CoordinateMap map(config, robot);
  GridExpansion out;
  const std::vector<Eigen::VectorXd> starts = Product(config.start), goals = Product(config.goal);
  // Joint configurations per grid point (IK once per pose).
  auto joints_of = [&](const std::vector<Eigen::VectorXd>& points, const char* what) {
    std::vector<std::pair<bool, Eigen::VectorXd>> q(points.size());
    for (size_t k = 0; k < points.size(); ++k) {
      std::string why;
      q[k].first = map.ToJoints(points[k], &q[k].second, &why);
      if (!q[k].first) out.skipped.push_back(std::string(what) + " " + why);
    }
    return q;
  };
  const auto q_starts = joints_of(starts, "start");
  const auto q_goals = joints_of(goals, "goal");
  for (double tf : config.tf.Values()) {
    for (size_t a = 0; a < starts.size(); ++a) {
      for (size_t b = 0; b < goals.size(); ++b) {
        ++out.pairs_considered;
        if (!AllHold(config.requirements, starts[a], goals[b])) {
          ++out.pairs_filtered;
          continue;
        }
        if (!q_starts[a].first || !q_goals[b].first) continue;
        GridTask t;
        t.index = static_cast<int>(out.tasks.size());
        t.task = Task{q_starts[a].second, q_goals[b].second, tf};
        t.start_coordinates = starts[a];
        t.goal_coordinates = goals[b];
        out.tasks.push_back(t);
      }
    }
  }
  if (out.tasks.empty()) {
    throw DatasetError(config.source + ": the grid has no task (" +
                       std::to_string(out.pairs_considered) + " pairs, " +
                       std::to_string(out.pairs_filtered) + " removed by the requirements, " +
                       std::to_string(out.skipped.size()) + " poses skipped)");
  }
  return out;
}

GridExpansion DrawEvaluationSet(const DatasetConfig& config, const dynamics::Robot& robot,
                                const EvaluationSetConfig& set) {
  const CoordinateMap map(config, robot);
  GridExpansion out;
  std::mt19937 rng(set.seed);
  auto uniform = [&](double lo, double hi) {
    return lo == hi ? lo : std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  const size_t dims = config.start.size();
  const int max_draws = 1000 * std::max(1, set.count);
  while (static_cast<int>(out.tasks.size()) < set.count && out.pairs_considered < max_draws) {
    ++out.pairs_considered;
    Eigen::VectorXd s(dims), g(dims);
    bool outside = false;
    for (size_t i = 0; i < dims; ++i) {
      for (auto [axis, x] :
           {std::pair{&config.start[i], &s(i)}, std::pair{&config.goal[i], &g(i)}}) {
        const double lo = std::min(axis->lo, axis->hi), hi = std::max(axis->lo, axis->hi);
        *x = uniform(lo - set.margin, hi + set.margin);
        outside = outside || *x < lo || *x > hi;
      }
    }
    const double tf = uniform(config.tf.lo - set.tf_margin, config.tf.hi + set.tf_margin);
    if (set.outside != outside || !(tf > 0.0) || !AllHold(config.requirements, s, g)) {
      ++out.pairs_filtered;
      continue;
    }
    Eigen::VectorXd q0, qf;
    std::string why;
    if (!map.ToJoints(s, &q0, &why) || !map.ToJoints(g, &qf, &why)) {
      ++out.pairs_filtered;
      continue;
    }
    GridTask t;
    t.index = static_cast<int>(out.tasks.size());
    t.task = Task{q0, qf, tf};
    t.start_coordinates = s;
    t.goal_coordinates = g;
    out.tasks.push_back(t);
  }
  if (static_cast<int>(out.tasks.size()) < set.count) {
    throw DatasetError(config.source + ": could only draw " + std::to_string(out.tasks.size()) +
                       " of " + std::to_string(set.count) + " evaluation tasks");
  }
  return out;
}

DatasetSummary GenerateDataset(const DatasetConfig& config, const dynamics::Robot& robot,
                               const GridExpansion& tasks, const std::string& out_dir,
                               const GenerateOptions& options) {
  const auto start_time = std::chrono::steady_clock::now();
  if (options.threads < 1) throw DatasetError("threads must be >= 1");
  if (options.shard_count < 1 || options.shard_index < 0 ||
      options.shard_index >= options.shard_count) {
    throw DatasetError("shard must be i/N with 0 <= i < N");
  }
  const int n = robot.model.nv();
  const fs::path dir(out_dir);
  std::error_code ec;
  // The directory must hold this dataset or nothing.
  const Json identity = ConfigIdentity(config, robot, tasks);
  const std::string manifest_path = (dir / kPartialDir / "manifest.json").string();
  if (fs::exists(dir / "meta.json") && !fs::exists(manifest_path)) {
    Json meta;
    try {
      meta = Json::parse(ReadText((dir / "meta.json").string(), "meta file"));
    } catch (const std::exception&) {
      throw DatasetError("'" + out_dir + "' holds a meta.json that is not this dataset's");
    }
    if (meta.value("identity", Json()) != identity) {
      throw DatasetError("'" + out_dir +
                         "' holds another dataset (different config, robot "
                         "files or grid); choose another --out or remove it");
    }
    DatasetSummary done;
    done.trajectories = meta["counts"]["trajectories"];
    done.samples = meta["counts"]["samples"];
    done.failed = meta["counts"]["failed"];
    done.complete = true;
    return done;  // already complete: nothing to do
  }
  fs::create_directories(dir / kPartialDir, ec);
  if (!fs::is_directory(dir / kPartialDir)) {
    throw DatasetError("cannot create output directory '" + out_dir + "'" +
                       (ec ? ": " + ec.message() : ""));
  }
  if (fs::exists(manifest_path)) {
    Json manifest;
    try {
      manifest = Json::parse(ReadText(manifest_path, "manifest"));
    } catch (const std::exception& e) {
      throw DatasetError("'" + manifest_path + "' is corrupted: " + e.what());
    }
    if (manifest != identity) {
      throw DatasetError("'" + out_dir +
                         "' holds a partial run of another dataset (different "
                         "config, robot files or grid); choose another --out or remove it");
    }
  } else {
    WriteFileAtomically(manifest_path, identity.dump(2) + "\n");
  }

  // Resume: what is already finished.
  const int total = static_cast<int>(tasks.tasks.size());
  std::vector<TrajectoryResult> results(total);
  std::vector<char> have(total, 0);  // char, not bool: written by several threads
  std::vector<int> todo;
  std::vector<std::string> warnings;
  for (const GridTask& t : tasks.tasks) {
    std::string warning;
    if (ReadPartial(out_dir, t.index, n, &results[t.index], &warning)) {
      have[t.index] = 1;
    } else {
      if (!warning.empty()) warnings.push_back(warning);
      if (t.index % options.shard_count == options.shard_index) todo.push_back(t.index);
    }
  }
  for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());

  // Solve what is left, in parallel; each finished trajectory goes to the partial store.
  const MinEnergyOracle oracle(robot, config.oracle);
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  const int count = static_cast<int>(todo.size());
  ParallelFor(count, options.threads, [&](int k) {
    const int index = todo[k];
    TrajectoryResult r = SolveOne(config, robot, oracle, tasks.tasks[index]);
    WritePartial(out_dir, r);
    results[index] = std::move(r);
    have[index] = 1;  // distinct indices per thread; read after the join
    const int d = ++done;
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      options.progress(d, count);
    }
  });

  DatasetSummary summary;
  summary.computed = static_cast<int>(todo.size());
  summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  if (!std::all_of(have.begin(), have.end(), [](char b) { return b != 0; })) {
    // A shard: the files are assembled once every trajectory is present.
    for (const TrajectoryResult& r : results) {
      summary.trajectories += r.ok ? 1 : 0;
      summary.failed += (!r.ok && !r.meta.is_null()) ? 1 : 0;
      summary.samples += r.samples;
    }
    return summary;
  }

  // Assemble samples.csv and meta.json, in grid order.
  std::string csv = Header(n);
  Json per_trajectory = Json::array(), failures = Json::array();
  for (const TrajectoryResult& r : results) {
    per_trajectory.push_back(r.meta);
    if (r.ok) {
      csv += r.rows;
      ++summary.trajectories;
      summary.samples += r.samples;
    } else {
      ++summary.failed;
      failures.push_back({{"traj", r.index}, {"failure", r.failure}});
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
                   {"urdf_hash", identity["urdf_hash"]},
                   {"actuators_hash", identity["actuators_hash"]},
                   {"joints", robot.model.joint_names}};
  meta["identity"] = identity;
  meta["config"] = Json::parse(config.text);
  meta["solver"] = {{"degree", config.oracle.degree},
                    {"segments", config.oracle.segments},
                    {"knot_grading", config.oracle.knot_grading},
                    {"quadrature_points", config.oracle.QuadraturePoints()},
                    {"max_iterations", config.oracle.max_iterations},
                    {"function_tolerance", config.oracle.function_tolerance},
                    {"max_terminal_position_error", config.max_terminal_position_error}};
  meta["counts"] = {{"trajectories", summary.trajectories},
                    {"samples", summary.samples},
                    {"failed", summary.failed},
                    {"grid_pairs", tasks.pairs_considered},
                    {"filtered_by_requirements", tasks.pairs_filtered},
                    {"skipped_poses", static_cast<int>(tasks.skipped.size())}};
  meta["skipped"] = tasks.skipped;
  meta["failures"] = failures;
  meta["trajectories"] = per_trajectory;
  WriteFileAtomically((dir / "samples.csv").string(), csv);
  WriteFileAtomically((dir / "meta.json").string(), meta.dump(1) + "\n");
  fs::remove_all(dir / kPartialDir, ec);
  summary.complete = true;
  summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return summary;
}

void MergeShards(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  const fs::path target = fs::path(out_dir) / kPartialDir;
  std::error_code ec;
  fs::create_directories(target, ec);
  if (!fs::is_directory(target)) throw DatasetError("cannot create '" + target.string() + "'");
  std::string manifest;
  for (const std::string& shard : shard_dirs) {
    const fs::path m = fs::path(shard) / kPartialDir / "manifest.json";
    if (!fs::exists(m)) throw DatasetError("'" + shard + "' holds no partial run (no manifest)");
    const std::string text = ReadText(m.string(), "manifest");
    if (manifest.empty()) manifest = text;
    if (text != manifest) throw DatasetError("shard '" + shard + "' is of another dataset");
  }
  if (fs::exists(target / "manifest.json") &&
      ReadText((target / "manifest.json").string(), "manifest") != manifest) {
    throw DatasetError("'" + out_dir + "' holds a partial run of another dataset than the shards");
  }
  for (const std::string& shard : shard_dirs) {
    const fs::path source = fs::path(shard) / kPartialDir;
    if (!fs::is_directory(source)) {
      throw DatasetError("'" + shard + "' holds no partial run (no " + kPartialDir + "/)");
    }
    for (const auto& entry : fs::directory_iterator(source)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("traj_", 0) != 0) continue;
      WriteFileAtomically((target / name).string(),
                          ReadText(entry.path().string(), "partial file"));
    }
  }
  if (!manifest.empty()) WriteFileAtomically((target / "manifest.json").string(), manifest);
}

}  // namespace ecotraj::ocp
