#include "ecotraj/dynamics/robot_loader.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <vector>

#include "ecotraj/dynamics/base/install_paths.h"
#include "ecotraj/dynamics/base/json_keys.h"
#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/kdl_chain.h"
#include "ecotraj/dynamics/rnea.h"

namespace ecotraj::dynamics {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

std::string ReadFile(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RobotDescriptionError(std::string("cannot open ") + what + " '" + path + "'");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

bool LooksLikePath(const std::string& s) {
  return s.find('/') != std::string::npos ||
         (s.size() > 5 && s.compare(s.size() - 5, 5, ".urdf") == 0);
}

double NumberField(const Json& obj, const std::string& key, const std::string& where) {
  const Json& value = obj.at(key);
  if (!value.is_number()) {
    throw RobotDescriptionError(where + ": '" + key + "' must be a number");
  }
  const double x = value.get<double>();
  if (!std::isfinite(x)) throw RobotDescriptionError(where + ": '" + key + "' is not finite");
  if (x < 0.0) {
    throw RobotDescriptionError(where + ": '" + key + "' = " + value.dump() + " is negative");
  }
  return x;
}

// A finite number of any sign (position limits).
double SignedNumberField(const Json& obj, const std::string& key, const std::string& where) {
  const Json& value = obj.at(key);
  if (!value.is_number()) {
    throw RobotDescriptionError(where + ": '" + key + "' must be a number");
  }
  const double x = value.get<double>();
  if (!std::isfinite(x)) throw RobotDescriptionError(where + ": '" + key + "' is not finite");
  return x;
}

// The limit keys of a joint entry override the URDF's <limit> values.
void ApplyLimitOverrides(const Json& j, const std::string& jw, JointLimits* limits) {
  if (j.contains("effort_limit_nm")) limits->effort = NumberField(j, "effort_limit_nm", jw);
  if (j.contains("velocity_limit_rad_s")) {
    limits->velocity = NumberField(j, "velocity_limit_rad_s", jw);
  }
  if (j.contains("position_lower_rad")) {
    limits->lower = SignedNumberField(j, "position_lower_rad", jw);
  }
  if (j.contains("position_upper_rad")) {
    limits->upper = SignedNumberField(j, "position_upper_rad", jw);
  }
  if (!(limits->lower <= limits->upper)) {
    std::ostringstream os;
    os << jw << ": position lower limit " << limits->lower << " rad is above the upper limit "
       << limits->upper << " rad";
    throw RobotDescriptionError(os.str());
  }
}

// The URDF's own effort and velocity values, which urdfdom reads without checking.
void CheckUrdfLimits(const Model& model, const std::string& where) {
  for (int i = 0; i < model.nv(); ++i) {
    const JointLimits& l = model.limits[i];
    const std::string jw = where + ", joint '" + model.joint_names[i] + "'";
    if (!(std::isfinite(l.effort) && l.effort >= 0.0)) {
      throw RobotDescriptionError(jw + ": the URDF's effort limit " + std::to_string(l.effort) +
                                  " must be finite and >= 0 (0 = none)");
    }
    if (!(std::isfinite(l.velocity) && l.velocity >= 0.0)) {
      throw RobotDescriptionError(jw + ": the URDF's velocity limit " + std::to_string(l.velocity) +
                                  " must be finite and >= 0 (0 = none)");
    }
  }
}

}  // namespace

Model BuildModel(const UrdfChain& chain) {
  Model model;
  model.name = chain.robot_name;
  // Pose of the current link in the frame of the last movable joint (or of the root).
  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();
  int body = -1;
  for (const UrdfChainElement& e : chain.elements) {
    if (e.type == UrdfChainElement::Type::kFixed) {
      pending = pending * e.origin;
      if (body >= 0) model.bodies[body].Merge(e.child_inertia, pending);
      continue;
    }
    model.joint_names.push_back(e.joint_name);
    model.joint_placement.push_back(pending * e.origin);
    model.joint_axis.push_back(e.axis);
    model.bodies.push_back(e.child_inertia);
    model.limits.push_back(e.limits);
    model.actuators.emplace_back();
    pending = Eigen::Isometry3d::Identity();
    ++body;
  }
  if (model.joint_names.empty()) {
    throw RobotDescriptionError("robot '" + chain.robot_name +
                                "' has no revolute or continuous joint");
  }
  if (model.nv() > kMaxMovableJoints) {
    throw RobotDescriptionError("robot '" + chain.robot_name + "' has " +
                                std::to_string(model.nv()) + " movable joints, more than the " +
                                std::to_string(kMaxMovableJoints) + " accepted");
  }
  model.tool_placement = pending;
  model.tool_frame = chain.elements.back().child_link;
  return model;
}

void ApplyActuatorJson(const std::string& json_text, const std::string& source, Model* model) {
  const std::string where = "actuator file '" + source + "'";
  Json doc = ParseJson<RobotDescriptionError, Json>(json_text, where);
  if (const std::string dup = FindDuplicateJsonKey(json_text); !dup.empty()) {
    throw RobotDescriptionError(where + ": " + dup);
  }
  if (!doc.is_object()) throw RobotDescriptionError(where + ": top level must be an object");
  static const std::set<std::string> kTopKeys = {"format", "version", "gravity_m_s2",
                                                 "joints", "comment", "sources"};
  CheckKeys<RobotDescriptionError>(doc, kTopKeys, where);
  if (!doc.contains("format") || doc["format"] != "ecotraj-actuators") {
    throw RobotDescriptionError(where + ": \"format\" must be \"ecotraj-actuators\"");
  }
  if (!doc.contains("version") || doc["version"] != 1) {
    throw RobotDescriptionError(where + ": unsupported \"version\" (this build reads version 1)");
  }
  if (doc.contains("gravity_m_s2")) {
    const Json& g = doc["gravity_m_s2"];
    if (!g.is_array() || g.size() != 3 || !std::all_of(g.begin(), g.end(), [](const Json& x) {
          return x.is_number() && std::isfinite(x.get<double>());
        })) {
      throw RobotDescriptionError(where + ": 'gravity_m_s2' must be 3 finite numbers");
    }
    model->gravity = Eigen::Vector3d(g[0].get<double>(), g[1].get<double>(), g[2].get<double>());
  }
  if (!doc.contains("joints") || !doc["joints"].is_object()) {
    throw RobotDescriptionError(where + ": 'joints' must be an object keyed by joint name");
  }
  const Json& joints = doc["joints"];
  for (auto it = joints.begin(); it != joints.end(); ++it) {
    if (model->JointIndex(it.key()) < 0) {
      std::string known;
      for (const auto& n : model->joint_names) known += (known.empty() ? "" : ", ") + n;
      throw RobotDescriptionError(where + ": unknown joint '" + it.key() +
                                  "' (the URDF's movable joints: " + known + ")");
    }
  }
  static const std::set<std::string> kJointKeys = {"r",
                                                   "armature_resistance_ohm",
                                                   "torque_constant_nm_per_a",
                                                   "gear_ratio",
                                                   "viscous_friction_nms",
                                                   "coulomb_friction_nm",
                                                   "coulomb_smoothing_rad_s",
                                                   "rotor_inertia_kgm2",
                                                   "effort_limit_nm",
                                                   "velocity_limit_rad_s",
                                                   "position_lower_rad",
                                                   "position_upper_rad",
                                                   "comment"};
  CheckUrdfLimits(*model, where);
  for (int i = 0; i < model->nv(); ++i) {
    const std::string& name = model->joint_names[i];
    if (!joints.contains(name)) {
      throw RobotDescriptionError(where + ": joint '" + name + "' is missing");
    }
    const Json& j = joints[name];
    const std::string jw = where + ", joint '" + name + "'";
    if (!j.is_object()) throw RobotDescriptionError(jw + ": must be an object");
    CheckKeys<RobotDescriptionError>(j, kJointKeys, jw);
    Actuator act;
    const bool has_motor =
        j.contains("armature_resistance_ohm") || j.contains("torque_constant_nm_per_a");
    double gear = 1.0;
    if (j.contains("gear_ratio")) {
      gear = NumberField(j, "gear_ratio", jw);
      if (gear <= 0.0) throw RobotDescriptionError(jw + ": 'gear_ratio' must be > 0");
    }
    if (j.contains("r") && has_motor) {
      throw RobotDescriptionError(jw + ": give either 'r' or the motor values, not both");
    }
    if (j.contains("r")) {
      act.r = NumberField(j, "r", jw);
    } else if (has_motor) {
      if (!j.contains("armature_resistance_ohm") || !j.contains("torque_constant_nm_per_a") ||
          !j.contains("gear_ratio")) {
        throw RobotDescriptionError(jw +
                                    ": motor values need armature_resistance_ohm, "
                                    "torque_constant_nm_per_a and gear_ratio");
      }
      const double kt = NumberField(j, "torque_constant_nm_per_a", jw);
      if (kt <= 0.0) throw RobotDescriptionError(jw + ": 'torque_constant_nm_per_a' must be > 0");
      act.r = JouleCoefficient(NumberField(j, "armature_resistance_ohm", jw), kt, gear);
    } else {
      throw RobotDescriptionError(jw + ": needs 'r' or the motor values");
    }
    if (j.contains("viscous_friction_nms"))
      act.viscous_friction = NumberField(j, "viscous_friction_nms", jw);
    if (j.contains("coulomb_friction_nm"))
      act.coulomb_friction = NumberField(j, "coulomb_friction_nm", jw);
    if (j.contains("coulomb_smoothing_rad_s")) {
      act.coulomb_smoothing = NumberField(j, "coulomb_smoothing_rad_s", jw);
    }
    if (j.contains("rotor_inertia_kgm2")) {
      act.reflected_inertia = NumberField(j, "rotor_inertia_kgm2", jw) * gear * gear;
    }
    std::string why;
    if (!act.IsValid(&why)) throw RobotDescriptionError(jw + ": " + why);
    ApplyLimitOverrides(j, jw, &model->limits[i]);
    model->actuators[i] = act;
  }
}

// The checks every loaded robot passes: a valid model, and a mass matrix that is positive
// definite (every joint moves some inertia) at q = 0 and at seeded configurations within the
// limits; a singular one (e.g. links without <inertial>) has no forward dynamics.
void CheckLoaded(const Robot& robot, const std::string& where) {
  constexpr double kPi = 3.14159265358979323846;
  std::string why;
  if (!robot.model.IsValid(&why)) throw RobotDescriptionError(where + ": " + why);
  const Model& model = robot.model;
  const int n = model.nv();
  Data data(model);
  std::mt19937 rng(1);
  for (int trial = 0; trial < 4; ++trial) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
    for (int i = 0; trial > 0 && i < n; ++i) {
      const double lo = std::max(model.limits[i].lower, -kPi);
      const double hi = std::min(model.limits[i].upper, kPi);
      q(i) = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    const Eigen::MatrixXd& mass = ComputeMassMatrix<double>(model, data, q);
    for (int i = 0; i < n; ++i) {
      if (!(mass(i, i) > 1e-12 * std::max(1.0, mass.diagonal().maxCoeff()))) {
        throw RobotDescriptionError(
            where + ": joint '" + model.joint_names[i] +
            "' moves no inertia (the links it carries have no <inertial>, or all their mass "
            "lies on its axis): the mass matrix is singular");
      }
    }
    if (Eigen::LLT<Eigen::MatrixXd>(mass).info() != Eigen::Success) {
      throw RobotDescriptionError(where + ": the mass matrix is singular at some configuration");
    }
  }
}

Robot LoadRobotFromStrings(const std::string& urdf_xml, const std::string& actuator_json) {
  Robot robot;
  const UrdfChain chain = ParseUrdfChain(urdf_xml, "<string>");
  robot.name = chain.robot_name;
  robot.model = BuildModel(chain);
  ApplyActuatorJson(actuator_json, "<string>", &robot.model);
  robot.kdl_chain = std::make_shared<const KDL::Chain>(ToKdlChain(chain));
  CheckLoaded(robot, "robot '" + robot.name + "'");
  return robot;
}

std::string ModelsDirectory() { return DataDirectory("ECOTRAJ_MODELS_DIR", "models"); }

std::vector<std::string> ShippedRobotNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(ModelsDirectory(), ec)) {
    if (entry.path().extension() == ".urdf") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

Robot LoadRobot(const std::string& name_or_path, const std::string& actuator_path) {
  if (name_or_path.empty()) throw RobotDescriptionError("no robot given (a name or a URDF path)");
  fs::path urdf;
  if (LooksLikePath(name_or_path)) {
    urdf = name_or_path;
  } else {
    urdf = fs::path(ModelsDirectory()) / (name_or_path + ".urdf");
    if (!fs::exists(urdf)) {
      std::string known;
      for (const auto& n : ShippedRobotNames()) known += (known.empty() ? "" : ", ") + n;
      throw RobotDescriptionError("unknown robot '" + name_or_path + "' (known: " + known +
                                  "; or give a path to a .urdf file)");
    }
  }
  if (!fs::exists(urdf))
    throw RobotDescriptionError("URDF file '" + urdf.string() + "' does not exist");
  fs::path actuators = actuator_path;
  if (actuators.empty()) {
    actuators = urdf.parent_path() / (urdf.stem().string() + ".actuators.json");
  }
  Robot robot;
  robot.urdf_path = urdf.string();
  robot.actuator_path = actuators.string();
  const UrdfChain chain = ReadUrdfChain(robot.urdf_path);
  robot.name = chain.robot_name;
  robot.model = BuildModel(chain);
  ApplyActuatorJson(ReadFile(robot.actuator_path, "actuator file"), robot.actuator_path,
                    &robot.model);
  robot.kdl_chain = std::make_shared<const KDL::Chain>(ToKdlChain(chain));
  CheckLoaded(robot, "robot '" + robot.name + "' (" + robot.urdf_path + ")");
  return robot;
}

}  // namespace ecotraj::dynamics
