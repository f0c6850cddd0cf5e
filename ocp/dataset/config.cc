#include "ecotraj/ocp/dataset/config.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "ecotraj/dynamics/base/install_paths.h"
#include "ecotraj/dynamics/base/json_keys.h"
#include "ecotraj/dynamics/ur_kinematics.h"
#include "ecotraj/ocp/dataset/read_text.h"

namespace ecotraj::ocp {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr const char* kFormat = "ecotraj-dataset-config";
constexpr long long kIntMax = std::numeric_limits<int>::max();
constexpr long long kUnsignedMax = std::numeric_limits<unsigned>::max();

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

// j[key] as an integer in [lo, hi], `fallback` when j has no `key`. Anything else (a string, a
// fraction, 1e300, an integer out of range) throws "WHERE.KEY must be an integer in [lo, hi]".
long long IntegerField(const Json& j, const char* key, long long fallback, long long lo,
                       long long hi, const std::string& where) {
  if (!j.contains(key)) return fallback;
  const Json& v = j[key];
  if (v.is_number_unsigned()
          ? v.get<unsigned long long>() <= static_cast<unsigned long long>(hi) &&
                static_cast<long long>(v.get<unsigned long long>()) >= lo
          : v.is_number_integer() && v.get<long long>() >= lo && v.get<long long>() <= hi) {
    return v.get<long long>();
  }
  throw DatasetError(where + "." + key + " must be an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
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
  if (!j.contains("samples")) throw DatasetError(where + ".samples must be an integer >= 1");
  axis.samples = static_cast<int>(IntegerField(j, "samples", 1, 1, kIntMax, where));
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
  if (!j.contains("count")) throw DatasetError(where + ".count must be an integer >= 0");
  set.count = static_cast<int>(IntegerField(j, "count", 0, 0, kIntMax, where));
  set.seed = static_cast<unsigned>(IntegerField(j, "seed", 0, 0, kUnsignedMax, where));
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
  if (!j.is_object()) throw DatasetError(where + ": top level must be an object");
  CheckKeys<DatasetError>(
      j,
      {"format", "version", "comment", "system", "robot", "sample_rate_hz", "tf_s", "space",
       "start", "goal", "ik_branch", "ur_geometry", "orientation_rpy", "requirements", "oracle",
       "max_terminal_position_error", "evaluation"},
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
    req.index = static_cast<int>(IntegerField(r, "index", 0, 0, kIntMax, rw));
    if (req.index < 0 || req.index >= static_cast<int>(c.start.size())) {
      throw DatasetError(rw + ": index out of range");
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
    const std::string ow = where + ".oracle";
    c.oracle.degree = static_cast<int>(IntegerField(o, "degree", c.oracle.degree, 0, kIntMax, ow));
    c.oracle.segments =
        static_cast<int>(IntegerField(o, "segments", c.oracle.segments, 0, kIntMax, ow));
    if (o.contains("knot_grading")) {
      c.oracle.knot_grading = ParseNumber(o["knot_grading"], ow + ".knot_grading");
    }
    c.oracle.max_iterations = static_cast<int>(
        IntegerField(o, "max_iterations", c.oracle.max_iterations, 0, kIntMax, ow));
    if (o.contains("function_tolerance")) {
      c.oracle.function_tolerance =
          ParseNumber(o["function_tolerance"], ow + ".function_tolerance");
    }
  }
  std::string why;
  if (!c.oracle.IsValid(&why)) throw DatasetError(where + ": " + why);
  if (j.contains("max_terminal_position_error")) {
    c.max_terminal_position_error =
        ParseNumber(j["max_terminal_position_error"], where + ".max_terminal_position_error");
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
