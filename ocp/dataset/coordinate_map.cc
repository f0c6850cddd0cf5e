#include "ecotraj/ocp/dataset/coordinate_map.h"

#include <cmath>
#include <sstream>

#include "ecotraj/dynamics/joint_wrap.h"
#include "ecotraj/dynamics/rnea.h"

namespace ecotraj::ocp {
namespace {

// The pose with position xyz and orientation rpy (about the fixed x, y, z axes).
Eigen::Isometry3d PoseAt(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(rpy(2), Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(rpy(1), Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(rpy(0), Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = xyz;
  return pose;
}

}  // namespace

CoordinateMap::CoordinateMap(const DatasetConfig& config, const dynamics::Robot& robot)
    : config_(config), robot_(robot) {
  if (!config.cartesian) return;
  if (config.ur_geometry != "ur5e") {
    throw DatasetError(config.source + ": unknown ur_geometry '" + config.ur_geometry +
                       "' (known: ur5e)");
  }
  if (robot.model.nv() != 6) {
    throw DatasetError(config.source + ": a cartesian grid needs a 6-joint UR arm, the " +
                       robot.name + " has " + std::to_string(robot.model.nv()) + " joints");
  }
  // The root frame from the DH base frame, fixed at q = 0.
  geometry_ = dynamics::UrGeometry::Ur5e();
  dynamics::Data data(robot.model);
  auto tool = [&](const Eigen::Matrix<double, 6, 1>& q) {
    dynamics::ForwardKinematics(robot.model, data, Eigen::VectorXd(q));
    return dynamics::ToolPose(robot.model, data);
  };
  const Eigen::Matrix<double, 6, 1> zero = Eigen::Matrix<double, 6, 1>::Zero();
  root_from_dh0_ = tool(zero) * dynamics::UrForwardKinematics(geometry_, zero).inverse();
  // The model must be that geometry: check at a second configuration.
  Eigen::Matrix<double, 6, 1> q;
  q << 0.3, -1.1, 0.9, -0.7, 1.2, 0.4;
  const Eigen::Isometry3d expected = root_from_dh0_ * dynamics::UrForwardKinematics(geometry_, q);
  if ((tool(q).matrix() - expected.matrix()).cwiseAbs().maxCoeff() > 1e-9) {
    throw DatasetError(config.source + ": the " + robot.name + "'s kinematics are not the " +
                       config.ur_geometry + " DH geometry (tool pose mismatch)");
  }
  const auto branch = dynamics::UrIkBranch::Parse(config.ik_branch);
  if (!branch) {
    throw DatasetError(config.source + ": unknown IK branch '" + config.ik_branch +
                       "' (e.g. right-down-noflip, righty-below-noflip)");
  }
  branch_ = *branch;
  const int n = robot.model.nv();
  if (config.reference_configuration.size() > 0) {
    if (config.reference_configuration.size() != n) {
      throw DatasetError(config.source + ": reference_configuration has " +
                         std::to_string(config.reference_configuration.size()) + " angles, the " +
                         robot.name + " has " + std::to_string(n) + " joints");
    }
    if (!config.reference_configuration.allFinite()) {
      throw DatasetError(config.source + ": reference_configuration is not finite");
    }
    reference_ = config.reference_configuration;
    return;
  }
  // Default: the branch's solution at the centre of the start ranges, else mid-limits.
  Eigen::VectorXd centre(static_cast<Eigen::Index>(config.start.size()));
  for (size_t a = 0; a < config.start.size(); ++a) {
    centre(static_cast<Eigen::Index>(a)) = 0.5 * (config.start[a].lo + config.start[a].hi);
  }
  std::string why;
  if (!Solve(centre, &reference_, &why)) {
    reference_.resize(n);
    for (int i = 0; i < n; ++i) {
      const auto& l = robot.model.limits[i];
      reference_(i) =
          std::isfinite(l.lower) && std::isfinite(l.upper) ? 0.5 * (l.lower + l.upper) : 0.0;
    }
  }
}

bool CoordinateMap::Solve(const Eigen::VectorXd& coordinates, Eigen::VectorXd* q,
                          std::string* why) const {
  const Eigen::Isometry3d target =
      root_from_dh0_.inverse() * PoseAt(coordinates, config_.orientation_rpy);
  Eigen::Matrix<double, 6, 1> sol;
  const auto status = dynamics::UrInverseKinematics(geometry_, target, branch_, &sol);
  if (status != dynamics::UrIkStatus::kOk) {
    std::ostringstream os;
    os << "pose (" << coordinates.transpose() << ") m: " << dynamics::ToString(status)
       << " on branch " << branch_.Name();
    *why = os.str();
    return false;
  }
  *q = sol;
  return true;
}

Task CoordinateMap::MakeTask(const Eigen::VectorXd& q0, const Eigen::VectorXd& qf,
                             double tf) const {
  if (!config_.cartesian) return Task{q0, qf, tf};
  return Task{q0, dynamics::NearestEquivalent(robot_.model, qf, q0), tf};
}

bool CoordinateMap::ToJoints(const Eigen::VectorXd& coordinates, Eigen::VectorXd* q,
                             std::string* why) const {
  if (!config_.cartesian) {
    *q = coordinates;
  } else {
    if (!Solve(coordinates, q, why)) return false;
    *q = dynamics::NearestEquivalent(robot_.model, *q, reference_);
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

}  // namespace ecotraj::ocp
