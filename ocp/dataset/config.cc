#include "ecotraj/ocp/dataset/config.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/base/install_paths.h"
#include "ecotraj/dynamics/base/json_keys.h"
#include "ecotraj/dynamics/ur_kinematics.h"
#include "ecotraj/ocp/dataset/read_text.h"

namespace ecotraj::ocp {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr const char* kFormat = "ecotraj-dataset-config";

// An integer JSON number in [lo, hi], checked before any conversion.
long long ParseInteger(const Json& j, long long lo, long long hi, const std::string& where) {
  const bool integral =
      j.is_number_integer() || (j.is_number_float() && std::isfinite(j.get<double>()) &&
                                j.get<double>() == std::floor(j.get<double>()));
  const double x = integral ? j.get<double>() : 0.0;
  if (!integral || !(x >= static_cast<double>(lo) && x <= static_cast<double>(hi))) {
    throw DatasetError(where + " = " + j.dump() + " must be an integer in [" + std::to_string(lo) +
                       ", " + std::to_string(hi) + "]");
  }
  return j.is_number_float() ? static_cast<long long>(x) : j.get<long long>();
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
    // The whole of `t` as a number ("3x" is not one).
    const auto whole = [](const std::string& t) {
      size_t used = 0;
      const double x = std::stod(t, &used);
      if (used != t.size()) throw InvalidArgument("trailing characters");
      return x;
    };
    if (pi != std::string::npos) {
      try {
        if (pi > 0) {
          if (s[pi - 1] != '*') throw InvalidArgument("no *");
          k = whole(s.substr(0, pi - 1));
        }
        const std::string rest = s.substr(pi + 2);
        if (!rest.empty()) {
          if (rest[0] != '/') throw InvalidArgument("no /");
          d = whole(rest.substr(1));
        }
        if (d == 0.0) throw InvalidArgument("zero");
        // Not numbers: "nan*pi", "1e308*pi", "pi/1e-320".
        const double x = sign * k * M_PI / d;
        if (std::isfinite(x)) return x;
      } catch (const std::exception&) {
      }
    }
  }
  throw DatasetError(where + " must be a number or an expression like \"-3*pi/4\"");
}

// j[key] as a string, `fallback` when j has no `key`; another type throws naming it.
std::string StringField(const Json& j, const char* key, const std::string& fallback,
                        const std::string& where) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_string()) throw DatasetError(where + ": \"" + key + "\" must be a string");
  return j[key].get<std::string>();
}

// Throws unless j is an object (checked before its keys are).
void RequireObject(const Json& j, const std::string& where) {
  if (!j.is_object()) throw DatasetError(where + " must be an object");
}

GridAxis ParseAxis(const Json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("range") || !j["range"].is_array() || j["range"].size() != 2) {
    throw DatasetError(where + " must be {\"range\": [lo, hi], \"samples\": N}");
  }
  GridAxis axis;
  axis.lo = ParseNumber(j["range"][0], where + ".range[0]");
  axis.hi = ParseNumber(j["range"][1], where + ".range[1]");
  if (!j.contains("samples") || !j["samples"].is_number_integer()) {
    throw DatasetError(where + ".samples must be an integer >= 1");
  }
  axis.samples = static_cast<int>(ParseInteger(j["samples"], 1, kMaxGridTasks, where + ".samples"));
  if (axis.lo > axis.hi) {
    throw DatasetError(where + ".range [" + FormatExact(axis.lo) + ", " + FormatExact(axis.hi) +
                       "] is inverted (lo > hi)");
  }
  if (axis.samples > 1 && axis.lo == axis.hi) {
    throw DatasetError(where + " has " + std::to_string(axis.samples) +
                       " samples of an empty range");
  }
  return axis;
}

EvaluationSetConfig ParseEvaluation(const Json& j, const std::string& where, bool outside) {
  RequireObject(j, where);
  CheckKeys<DatasetError>(j, {"count", "seed", "margin", "tf_margin_s"}, where);
  EvaluationSetConfig set;
  set.outside = outside;
  if (!j.contains("count") || !j["count"].is_number_integer()) {
    throw DatasetError(where + ".count must be an integer >= 0");
  }
  set.count = static_cast<int>(ParseInteger(j["count"], 0, kMaxGridTasks, where + ".count"));
  if (j.contains("seed")) {
    set.seed = static_cast<unsigned>(ParseInteger(j["seed"], 0, 4294967295LL, where + ".seed"));
  }
  if (j.contains("margin")) set.margin = ParseNumber(j["margin"], where + ".margin");
  if (j.contains("tf_margin_s"))
    set.tf_margin = ParseNumber(j["tf_margin_s"], where + ".tf_margin_s");
  std::string why;
  if (!set.IsValid(&why)) throw DatasetError(where + ": " + why);
  return set;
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

bool AllHold(const std::vector<Requirement>& requirements, const Eigen::VectorXd& start,
             const Eigen::VectorXd& goal) {
  for (const Requirement& r : requirements) {
    if (!r.Holds(start, goal)) return false;
  }
  return true;
}

bool EvaluationSetConfig::IsValid(std::string* error) const {
  std::string why;
  if (count < 0) {
    why = "count must be >= 0";
  } else if (!(margin >= 0.0) || !(tf_margin >= 0.0)) {
    why = "margins must be >= 0";
  } else if (outside && count > 0 && margin <= 0.0) {
    why = "an outside set needs margin > 0";
  } else {
    return true;
  }
  if (error) *error = why;
  return false;
}

DatasetConfig ParseDatasetConfig(const std::string& json_text, const std::string& source) {
  const std::string where = "dataset config '" + source + "'";
  Json j = ParseJson<DatasetError, Json>(json_text, where);
  if (const std::string dup = FindDuplicateJsonKey(json_text); !dup.empty()) {
    throw DatasetError(where + ": " + dup);
  }
  if (!j.is_object()) throw DatasetError(where + ": top level must be an object");
  CheckKeys<DatasetError>(
      j,
      {"format", "version", "comment", "system", "robot", "sample_rate_hz", "tf_s", "space",
       "start", "goal", "ik_branch", "ur_geometry", "orientation_rpy", "requirements", "oracle",
       "max_terminal_position_error", "evaluation", "reference_configuration"},
      where);
  if (!j.contains("format") || j["format"] != kFormat) {
    throw DatasetError(where + ": \"format\" must be \"" + kFormat + "\"");
  }
  if (!j.contains("version") || j["version"] != 1)
    throw DatasetError(where + ": unsupported \"version\" (reads 1)");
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
  if (c.tf.hi * c.sample_rate_hz + 1.0 > kMaxTrajectorySamples) {
    throw DatasetError(where + ": sample_rate_hz = " + FormatExact(c.sample_rate_hz) +
                       " Hz over tf = " + FormatExact(c.tf.hi) + " s gives more than " +
                       std::to_string(kMaxTrajectorySamples) + " samples per trajectory");
  }
  const std::string space = StringField(j, "space", "joint", where);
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
  // The grid's size before it is expanded (ExpandGrid builds every start and goal point).
  double pairs = c.tf.samples;
  for (const std::vector<GridAxis>* axes : {&c.start, &c.goal}) {
    for (const GridAxis& a : *axes) pairs *= a.samples;
  }
  if (pairs > kMaxGridTasks) {
    throw DatasetError(where + ": the grid has " + FormatExact(pairs) +
                       " (tf, start, goal) combinations, more than the " +
                       std::to_string(kMaxGridTasks) + " accepted");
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
    c.ur_geometry = StringField(j, "ur_geometry", "ur5e", where);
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
  if (j.contains("reference_configuration")) {
    // Its length is checked against the robot's joints by the coordinate map.
    const Json& r = j["reference_configuration"];
    if (!c.cartesian)
      throw DatasetError(where + ": reference_configuration is for a cartesian grid");
    if (!r.is_array() || r.empty())
      throw DatasetError(where + ": reference_configuration must be a non-empty array of angles");
    c.reference_configuration.resize(static_cast<Eigen::Index>(r.size()));
    for (size_t k = 0; k < r.size(); ++k) {
      c.reference_configuration(static_cast<Eigen::Index>(k)) =
          ParseNumber(r[k], where + ".reference_configuration[" + std::to_string(k) + "]");
    }
  }
  static const std::set<std::string> kTypes = {"abs_goal_greater", "min_abs_delta", "not_equal",
                                               "increase", "min_l1_delta"};
  for (const Json& r : j.value("requirements", Json::array())) {
    const std::string rw = where + ": requirement " + r.dump();
    if (!r.is_object() || !r.contains("type") || !r["type"].is_string() ||
        !kTypes.count(r["type"].get<std::string>())) {
      throw DatasetError(rw +
                         " has no known \"type\" (abs_goal_greater, min_abs_delta, "
                         "not_equal, increase, min_l1_delta)");
    }
    CheckKeys<DatasetError>(r, {"type", "index", "value"}, rw);
    Requirement req;
    req.type = r["type"];
    if (r.contains("index")) {
      req.index = static_cast<int>(
          ParseInteger(r["index"], 0, static_cast<long long>(c.start.size()) - 1, rw + ".index"));
    }
    if (r.contains("value")) req.value = ParseNumber(r["value"], rw + ".value");
    c.requirements.push_back(req);
  }
  if (j.contains("oracle")) {
    const Json& o = j["oracle"];
    RequireObject(o, where + ".oracle");
    CheckKeys<DatasetError>(
        o, {"degree", "segments", "knot_grading", "max_iterations", "function_tolerance"},
        where + ".oracle");
    // Integers within int here; their domains are OracleOptions::IsValid's, below.
    const auto integer = [&](const char* key, int* value) {
      if (o.contains(key)) {
        *value = static_cast<int>(ParseInteger(o[key], std::numeric_limits<int>::min(),
                                               std::numeric_limits<int>::max(),
                                               where + ".oracle." + key));
      }
    };
    integer("degree", &c.oracle.degree);
    integer("segments", &c.oracle.segments);
    integer("max_iterations", &c.oracle.max_iterations);
    if (o.contains("knot_grading")) {
      c.oracle.knot_grading = ParseNumber(o["knot_grading"], where + ".oracle.knot_grading");
    }
    if (o.contains("function_tolerance")) {
      c.oracle.function_tolerance =
          ParseNumber(o["function_tolerance"], where + ".oracle.function_tolerance");
    }
  }
  std::string why;
  if (!c.oracle.IsValid(&why)) throw DatasetError(where + ": " + why);
  if (j.contains("max_terminal_position_error")) {
    c.max_terminal_position_error =
        ParseNumber(j["max_terminal_position_error"], where + ".max_terminal_position_error");
    // 0 would fail every task (no replay ends exactly), a negative bound too.
    if (!(c.max_terminal_position_error > 0.0)) {
      throw DatasetError(where + ": max_terminal_position_error = " +
                         FormatExact(c.max_terminal_position_error) + " must be > 0 (rad)");
    }
  }
  if (j.contains("evaluation")) {
    const Json& e = j["evaluation"];
    RequireObject(e, where + ".evaluation");
    CheckKeys<DatasetError>(e, {"inside", "outside"}, where + ".evaluation");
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

}  // namespace ecotraj::ocp
