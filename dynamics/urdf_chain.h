// Reading a URDF (with urdfdom) into the list of joints from the root link to the single tip link.
//
// Accepted: a serial chain, i.e. every link has at most one child joint, of `revolute`,
// `continuous` (no position limits) and `fixed` joints. Refused, with a message naming the
// offending link or joint: a file that is missing or not valid URDF (or not UTF-8), a branched
// tree, links and joints that are not a tree (a link that is the child of two joints, a joint
// loop, a link not connected to the root), and prismatic, floating or planar joints. Fixed joints
// are kept here; Model building merges them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/model.h"

namespace ecotraj::dynamics {

/// Sizes refused before anything is built (a chain of this length is far beyond any arm; the
/// oracle's cost grows with the cube of the joint count): the URDF text, the joints of the chain
/// (fixed ones included) and its movable joints (checked when the Model is built).
constexpr size_t kMaxUrdfBytes = size_t{16} << 20;
constexpr int kMaxChainJoints = 256;
constexpr int kMaxMovableJoints = 64;

/// Error raised for any unusable robot description (URDF or actuator file).
class RobotDescriptionError : public Error {
 public:
  using Error::Error;
};

/// One joint of the chain and the link it carries.
struct UrdfChainElement {
  enum class Type { kRevolute, kContinuous, kFixed };
  std::string joint_name;
  Type type = Type::kFixed;
  Eigen::Isometry3d origin =
      Eigen::Isometry3d::Identity();                ///< child frame in parent frame at q = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit, in the child frame
  JointLimits limits;
  std::string child_link;
  BodyInertia child_inertia;  ///< of the child link, in the child link frame
};

struct UrdfChain {
  std::string robot_name;
  std::string root_link;
  BodyInertia root_inertia;
  std::vector<UrdfChainElement> elements;  ///< root to tip
};

/// Parses URDF text. `source` names it in error messages (a path or "<string>").
UrdfChain ParseUrdfChain(const std::string& xml, const std::string& source);

/// Reads and parses a URDF file.
UrdfChain ReadUrdfChain(const std::string& path);

}  // namespace ecotraj::dynamics
