// Grid coordinates to joints (ocp/dataset/coordinate_map.h): a joint grid's coordinates are the
// joints, limits apply to both kinds, a Cartesian position maps through the UR IK to a pose our
// forward kinematics reaches, and Cartesian setups that do not fit the robot are refused.
#include "ecotraj/ocp/dataset/coordinate_map.h"

#include <gtest/gtest.h>

#include <string>

#include "ecotraj/dynamics/rnea.h"
#include "tests/ocp/dataset/dataset_test_util.h"

namespace ecotraj::ocp {
namespace {

using namespace dataset_test;

TEST(CoordinateMap, JointCoordinatesAreTheJoints) {
  const dynamics::Robot& robot = RobotNamed("scara");
  const DatasetConfig config = ParseDatasetConfig(kScaraDatasetConfig, "scara-map.json");
  const CoordinateMap map(config, robot);
  const Eigen::VectorXd x = (Eigen::VectorXd(2) << 0.3, -0.7).finished();
  Eigen::VectorXd q;
  std::string why;
  ASSERT_TRUE(map.ToJoints(x, &q, &why)) << why;
  EXPECT_EQ(q, x);
  Eigen::VectorXd beyond = x;
  beyond(1) = robot.model.limits[1].upper + 0.1;
  EXPECT_FALSE(map.ToJoints(beyond, &q, &why));
  EXPECT_NE(why.find(robot.model.joint_names[1]), std::string::npos) << why;
  EXPECT_NE(why.find("outside its limits"), std::string::npos) << why;
}

TEST(CoordinateMap, CartesianPositionsThroughTheIk) {
  const dynamics::Robot& robot = RobotNamed("ur5e");
  const DatasetConfig config = ParseDatasetConfig(Ur5eConfigText(), "ur5e-map.json");
  const CoordinateMap map(config, robot);
  const Eigen::Vector3d target(0.4, -0.25, 0.2);
  Eigen::VectorXd q;
  std::string why;
  ASSERT_TRUE(map.ToJoints(target, &q, &why)) << why;
  ASSERT_EQ(q.size(), 6);
  dynamics::Data data(robot.model);
  dynamics::ForwardKinematics(robot.model, data, q);
  EXPECT_LT((dynamics::ToolPose(robot.model, data).translation() - target).norm(), 1e-9);
  EXPECT_FALSE(map.ToJoints(Eigen::Vector3d(2.0, 0.0, 0.2), &q, &why));
  EXPECT_NE(why.find("unreachable on branch right-down-noflip"), std::string::npos) << why;
}

TEST(CoordinateMap, CartesianSetupsThatDoNotFitAreRefused) {
  const DatasetConfig config = ParseDatasetConfig(Ur5eConfigText(), "ur5e-map.json");
  ExpectDatasetError([&] { const CoordinateMap map(config, RobotNamed("pendulum")); },
                     {"ur5e-map.json", "6-joint UR arm", "1 joints"});
  DatasetConfig other = config;
  other.ur_geometry = "ur10e";
  ExpectDatasetError([&] { const CoordinateMap map(other, RobotNamed("ur5e")); },
                     {"unknown ur_geometry 'ur10e'"});
}

}  // namespace
}  // namespace ecotraj::ocp
