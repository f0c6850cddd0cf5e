// The shipped UR5e URDF against Universal Robots' DH parameters, and the closed-form IK through
// the model's own forward kinematics.
#include <gtest/gtest.h>

#include <random>

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/dynamics/ur_kinematics.h"

namespace ecotraj::dynamics {
namespace {

// base_link (REP-103) is the DH base frame rotated by pi about z.
Eigen::Isometry3d BaseLinkFromDhBase() {
  return Eigen::Isometry3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
}

TEST(Ur5eModel, UrdfToolPoseEqualsDhForwardKinematics) {
  const Robot robot = LoadRobot("ur5e");
  Data data(robot.model);
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  for (int k = 0; k < 1000; ++k) {
    Eigen::Matrix<double, 6, 1> q;
    for (int i = 0; i < 6; ++i) q(i) = angle(rng);
    ForwardKinematics(robot.model, data, Eigen::VectorXd(q));
    const Eigen::Isometry3d urdf = ToolPose(robot.model, data);
    const Eigen::Isometry3d dh = BaseLinkFromDhBase() * UrForwardKinematics(UrGeometry::Ur5e(), q);
    ASSERT_LE((urdf.matrix() - dh.matrix()).cwiseAbs().maxCoeff(), 1e-12) << "sample " << k;
  }
}

TEST(Ur5eModel, InverseKinematicsReachesUrdfPosesOnEveryBranch) {
  const Robot robot = LoadRobot("ur5e");
  Data data(robot.model);
  std::mt19937 rng(100);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  int solved = 0;
  for (int k = 0; k < 1000; ++k) {
    Eigen::Matrix<double, 6, 1> q;
    for (int i = 0; i < 6; ++i) q(i) = angle(rng);
    ForwardKinematics(robot.model, data, Eigen::VectorXd(q));
    const Eigen::Isometry3d target = ToolPose(robot.model, data);
    const Eigen::Isometry3d target_dh = BaseLinkFromDhBase().inverse() * target;
    for (const UrIkBranch& branch : UrIkBranch::All()) {
      Eigen::Matrix<double, 6, 1> sol;
      if (UrInverseKinematics(UrGeometry::Ur5e(), target_dh, branch, &sol) != UrIkStatus::kOk)
        continue;
      ++solved;
      ForwardKinematics(robot.model, data, Eigen::VectorXd(sol));
      const Eigen::Isometry3d reached = ToolPose(robot.model, data);
      ASSERT_LE((reached.translation() - target.translation()).norm(), 1e-9)
          << "sample " << k << " branch " << branch.Name();
      ASSERT_LE((reached.linear() - target.linear()).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
  EXPECT_GT(solved, 4 * 1000);  // most poses have most of their 8 branches
}

}  // namespace
}  // namespace ecotraj::dynamics
