#include "ecotraj/dynamics/urdf_chain.h"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

namespace ecotraj::dynamics {
namespace {

// Collects urdfdom's error messages so they can be reported in our exception.
class CaptureOutput : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!errors.empty()) errors += "; ";
      errors += text;
    }
  }
  std::string messages;  // warnings and errors
  std::string errors;    // errors only: urdfdom logs some (e.g. a malformed <inertial>) and
                         // goes on with defaults, which would silently change the robot
};

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  out.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return out;
}

BodyInertia ToBodyInertia(const urdf::InertialSharedPtr& inertial) {
  BodyInertia body;
  if (!inertial) return body;
  const Eigen::Isometry3d origin = ToIsometry(inertial->origin);
  Eigen::Matrix3d i;
  i << inertial->ixx, inertial->ixy, inertial->ixz, inertial->ixy, inertial->iyy, inertial->iyz,
      inertial->ixz, inertial->iyz, inertial->izz;
  body.mass = inertial->mass;
  body.com = origin.translation();
  body.inertia = origin.linear() * i * origin.linear().transpose();
  return body;
}

// The offset of the first byte of `text` that does not start or continue a well-formed UTF-8
// sequence, or npos. (TinyXML, under urdfdom, steps over a multi-byte sequence by its lead byte
// alone and reads past the end of a text that ends inside one.)
size_t InvalidUtf8At(const std::string& text) {
  const auto* u = reinterpret_cast<const unsigned char*>(text.data());
  const size_t n = text.size();
  for (size_t i = 0; i < n;) {
    const unsigned c = u[i];
    size_t len = 1;
    unsigned lo = 0x80, hi = 0xBF;  // the range of the second byte
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;  // no overlong form
      if (c == 0xED) hi = 0x9F;  // no surrogate
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;  // <= U+10FFFF
    } else {
      return i;
    }
    if (i + len > n || u[i + 1] < lo || u[i + 1] > hi) return i;
    for (size_t k = 2; k < len; ++k) {
      if ((u[i + k] & 0xC0) != 0x80) return i;
    }
    i += len;
  }
  return std::string::npos;
}

std::string TypeName(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

}  // namespace

UrdfChain ParseUrdfChain(const std::string& xml, const std::string& source) {
  if (xml.size() > kMaxUrdfBytes) {
    throw RobotDescriptionError("URDF '" + source + "' has " + std::to_string(xml.size()) +
                                " bytes, more than the " + std::to_string(kMaxUrdfBytes) +
                                " accepted");
  }
  if (const size_t bad = InvalidUtf8At(xml); bad != std::string::npos) {
    throw RobotDescriptionError("URDF '" + source + "' is not valid UTF-8 (byte " +
                                std::to_string(bad) + ")");
  }
  // console_bridge's handler is process-global.
  static std::mutex mutex;
  urdf::ModelInterfaceSharedPtr model;
  CaptureOutput capture;
  {
    std::lock_guard<std::mutex> lock(mutex);
    console_bridge::useOutputHandler(&capture);
    model = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
  }
  // urdfdom links hold their children by shared_ptr, so joints that form a loop (a link that is
  // its own parent's child) make a cycle that would never be freed: the links' child pointers
  // are cut when this function returns or throws.
  struct CutChildPointers {
    urdf::ModelInterfaceSharedPtr model;
    ~CutChildPointers() {
      if (!model) return;
      for (auto& [name, l] : model->links_) {
        l->child_links.clear();
        l->child_joints.clear();
      }
    }
  } cut{model};
  if (!model) {
    throw RobotDescriptionError("URDF '" + source + "' is not valid URDF" +
                                (capture.messages.empty() ? "" : ": " + capture.messages));
  }
  if (!capture.errors.empty()) {
    throw RobotDescriptionError("URDF '" + source + "' is not valid URDF: " + capture.errors);
  }
  // urdfdom accepts links and joints that do not form a tree: a link that is the child of two
  // joints (it keeps one as the parent; a loop back into the chain is one) and a loop away from
  // the root (its links are then not connected to it). Refused here, naming the link.
  std::map<std::string, std::string> parent_joint;  // child link -> the first joint naming it
  for (const auto& [name, joint] : model->joints_) {
    const auto [it, inserted] = parent_joint.emplace(joint->child_link_name, name);
    if (!inserted) {
      throw RobotDescriptionError("URDF '" + source + "' is not a tree: link '" +
                                  joint->child_link_name + "' is the child of two joints ('" +
                                  it->second + "', '" + name + "')");
    }
  }
  UrdfChain chain;
  chain.robot_name = model->getName();
  urdf::LinkConstSharedPtr link = model->getRoot();
  if (!link) throw RobotDescriptionError("URDF '" + source + "' has no root link");
  std::set<std::string> visited = {link->name};
  chain.root_link = link->name;
  chain.root_inertia = ToBodyInertia(link->inertial);
  while (!link->child_joints.empty()) {
    if (link->child_joints.size() > 1) {
      std::string names;
      for (const auto& j : link->child_joints)
        names += (names.empty() ? "'" : ", '") + j->name + "'";
      throw RobotDescriptionError("URDF '" + source + "': link '" + link->name + "' has " +
                                  std::to_string(link->child_joints.size()) + " child joints (" +
                                  names + "); only serial chains are supported");
    }
    const urdf::JointSharedPtr& joint = link->child_joints.front();
    if (chain.elements.size() >= static_cast<size_t>(kMaxChainJoints)) {
      throw RobotDescriptionError("URDF '" + source + "' has more than " +
                                  std::to_string(kMaxChainJoints) + " joints in its chain");
    }
    UrdfChainElement e;
    e.joint_name = joint->name;
    e.child_link = joint->child_link_name;
    e.origin = ToIsometry(joint->parent_to_joint_origin_transform);
    switch (joint->type) {
      case urdf::Joint::REVOLUTE:
        e.type = UrdfChainElement::Type::kRevolute;
        break;
      case urdf::Joint::CONTINUOUS:
        e.type = UrdfChainElement::Type::kContinuous;
        break;
      case urdf::Joint::FIXED:
        e.type = UrdfChainElement::Type::kFixed;
        break;
      default:
        throw RobotDescriptionError("URDF '" + source + "': joint '" + joint->name + "' is " +
                                    TypeName(joint->type) +
                                    "; only revolute, continuous and fixed joints are supported");
    }
    if (e.type != UrdfChainElement::Type::kFixed) {
      e.axis = Eigen::Vector3d(joint->axis.x, joint->axis.y, joint->axis.z);
      const double norm = e.axis.norm();
      if (!std::isfinite(norm) || norm < 1e-12) {
        throw RobotDescriptionError("URDF '" + source + "': joint '" + joint->name +
                                    "' has a zero axis");
      }
      e.axis /= norm;
      constexpr double kInf = std::numeric_limits<double>::infinity();
      e.limits.lower = -kInf;
      e.limits.upper = kInf;
      if (joint->limits) {
        if (e.type == UrdfChainElement::Type::kRevolute) {
          e.limits.lower = joint->limits->lower;
          e.limits.upper = joint->limits->upper;
          if (!(e.limits.lower <= e.limits.upper)) {
            throw RobotDescriptionError("URDF '" + source + "': joint '" + joint->name +
                                        "' has lower limit above upper limit");
          }
        }
        e.limits.velocity = joint->limits->velocity;
        e.limits.effort = joint->limits->effort;
      } else if (e.type == UrdfChainElement::Type::kRevolute) {
        throw RobotDescriptionError("URDF '" + source + "': revolute joint '" + joint->name +
                                    "' has no <limit>");
      }
    }
    link = model->getLink(joint->child_link_name);
    if (!link) {
      throw RobotDescriptionError("URDF '" + source + "': joint '" + joint->name +
                                  "' names a missing child link");
    }
    visited.insert(link->name);
    e.child_inertia = ToBodyInertia(link->inertial);
    chain.elements.push_back(e);
  }
  for (const auto& [name, unused] : model->links_) {
    if (!visited.count(name)) {
      throw RobotDescriptionError("URDF '" + source + "' is not a tree: link '" + name +
                                  "' is not connected to the root link '" + chain.root_link +
                                  "' (its joints form a loop)");
    }
  }
  return chain;
}

UrdfChain ReadUrdfChain(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RobotDescriptionError("cannot open URDF file '" + path + "'");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return ParseUrdfChain(buffer.str(), path);
}

}  // namespace ecotraj::dynamics
