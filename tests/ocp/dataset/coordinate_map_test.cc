// Grid coordinates to joints (ocp/dataset/coordinate_map.h): a joint grid's coordinates are the
// joints, limits apply to both kinds, a Cartesian position maps through the UR IK to a pose our
// forward kinematics reaches, and Cartesian setups that do not fit the robot are refused.
// Shortest joint paths: starts take the 2pi-equivalents nearest the reference configuration
// (the config's or the default), goals those nearest their start, within the limits; on the
// shipped UR5e config no grid or evaluation task turns a joint by more than pi.
#include "ecotraj/ocp/dataset/coordinate_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/ocp/dataset/evaluation_set.h"
#include "ecotraj/ocp/dataset/grid.h"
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

// ---- shortest joint paths ------------------------------------------------------------------

// The same pose: equal up to 2 pi per joint.
void ExpectEquivalent(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  ASSERT_EQ(a.size(), b.size());
  for (int i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(std::remainder(a(i) - b(i), 2 * kPi), 0.0, 1e-12) << "joint " << i;
  }
}

// q_i is the 2pi-equivalent within the limits nearest ref_i: |q_i - ref_i| <= pi, or the
// equivalent one turn towards ref_i is outside the limits.
void ExpectNearest(const dynamics::Model& model, const Eigen::VectorXd& q,
                   const Eigen::VectorXd& ref) {
  for (int i = 0; i < model.nv(); ++i) {
    const auto& l = model.limits[i];
    EXPECT_GE(q(i), l.lower) << model.joint_names[i];
    EXPECT_LE(q(i), l.upper) << model.joint_names[i];
    const double d = q(i) - ref(i);
    if (std::abs(d) <= kPi + 1e-12) continue;
    const double towards = q(i) - std::copysign(2 * kPi, d);
    EXPECT_TRUE(towards < l.lower || towards > l.upper)
        << model.joint_names[i] << " = " << q(i) << " is " << d << " from " << ref(i)
        << " although " << towards << " is inside its limits";
  }
}

TEST(CoordinateMap, DefaultReferenceIsTheBranchAtTheCentreOfTheStarts) {
  const dynamics::Robot& robot = RobotNamed("ur5e");
  const DatasetConfig config = ParseDatasetConfig(Ur5eConfigText(), "ur5e-map.json");
  const CoordinateMap map(config, robot);
  // Centre of x [0.3, 0.5], y [-0.5, 0], z [0, 0.5]: its IK solution is its own nearest
  // equivalent, so ToJoints gives the reference itself.
  Eigen::VectorXd q;
  std::string why;
  ASSERT_TRUE(map.ToJoints(Eigen::Vector3d(0.4, -0.25, 0.25), &q, &why)) << why;
  ASSERT_EQ(map.reference().size(), 6);
  EXPECT_LT((q - map.reference()).cwiseAbs().maxCoeff(), 1e-12);
  // The workspace (y <= 0 in a base frame turned by pi) lies at shoulder_pan ~ +-pi.
  EXPECT_GT(std::abs(map.reference()(0)), 2.0);
  // Start x in [0.4, 2.0] m: the centre (x = 1.2 m) is out of reach, so the middle of the
  // limits, q = 0 (every UR5e limit is symmetric).
  const DatasetConfig far_config =
      ParseDatasetConfig(Ur5eConfigText(R"({"range": [0.4, 2.0], "samples": 2})"), "far.json");
  const CoordinateMap far(far_config, robot);
  EXPECT_EQ(far.reference(), Eigen::VectorXd::Zero(6));
  // A joint grid has none.
  const DatasetConfig scara = ParseDatasetConfig(kScaraDatasetConfig, "s.json");
  EXPECT_EQ(CoordinateMap(scara, RobotNamed("scara")).reference().size(), 0);
}

TEST(CoordinateMap, StartsAreNearestTheReferenceWithinTheLimits) {
  const dynamics::Robot& robot = RobotNamed("ur5e");
  const std::string base = Ur5eConfigText();
  // Default, and two explicit references: one on the other side of the seam (pan -pi: every
  // start's pan < 0; wrist_3 2 pi, the IK's (-pi, 0] moved up by 2 pi: wrist_3 > 0), one at 0.
  for (const std::string& ref :
       {std::string(),
        std::string(R"("reference_configuration": ["-pi", -1.5, -1.5,)"
                    R"( -1.5, 1.5, "2*pi"],)"),
        std::string(R"("reference_configuration": [0, 0, 0, 0, 0, 0],)")}) {
    SCOPED_TRACE(ref);
    const DatasetConfig config = ParseDatasetConfig(
        Replace(base, R"("space": "cartesian",)", R"("space": "cartesian",)" + ref),
        "ur5e-ref.json");
    const CoordinateMap map(config, robot);
    const DatasetConfig raw_config = ParseDatasetConfig(base, "ur5e.json");
    const CoordinateMap raw_map(raw_config, robot);
    for (double x : {0.3, 0.5}) {
      for (double y : {-0.5, -0.2, 0.0}) {
        for (double z : {0.0, 0.5}) {
          Eigen::VectorXd q, other;
          std::string why;
          ASSERT_TRUE(map.ToJoints(Eigen::Vector3d(x, y, z), &q, &why)) << why;
          ASSERT_TRUE(raw_map.ToJoints(Eigen::Vector3d(x, y, z), &other, &why)) << why;
          ExpectEquivalent(q, other);  // the same pose
          ExpectNearest(robot.model, q, map.reference());
          if (!ref.empty() && ref.find("-pi") != std::string::npos) {
            EXPECT_LT(q(0), 0.0);
            EXPECT_GT(q(5), 0.0);
          }
        }
      }
    }
  }
}

TEST(CoordinateMap, GoalsTakeTheShortWayFromTheirStart) {
  const dynamics::Robot& robot = RobotNamed("ur5e");
  const DatasetConfig config = ParseDatasetConfig(Ur5eConfigText(), "ur5e-map.json");
  const CoordinateMap map(config, robot);
  Eigen::VectorXd q0(6), qf(6);
  q0 << 3.0, -1.0, 3.0, -6.0, 0.5, 0.0;
  qf << -3.0, -1.2, -3.0, 0.1, 0.5, 0.2;
  const Task t = map.MakeTask(q0, qf, 2.5);
  EXPECT_EQ(t.q0, q0);
  EXPECT_EQ(t.tf, 2.5);
  Eigen::VectorXd expected(6);
  // pan: the short way (+0.28); elbow (+-pi): -3 + 2 pi is outside, the long way stays;
  // wrist_1: 0.1 - 2 pi = -6.18 is 0.18 from -6.
  expected << -3.0 + 2 * kPi, -1.2, -3.0, 0.1 - 2 * kPi, 0.5, 0.2;
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(t.qf(i), expected(i)) << i;
  // A joint grid's task is taken as given.
  const DatasetConfig joint_config = ParseDatasetConfig(PendulumConfigText(), "p.json");
  const CoordinateMap joints(joint_config, RobotNamed("pendulum"));
  const Task p =
      joints.MakeTask(Eigen::VectorXd::Constant(1, -3.0), Eigen::VectorXd::Constant(1, 3.0), 1.0);
  EXPECT_EQ(p.qf(0), 3.0);
}

TEST(CoordinateMap, BadReferenceConfigurationsAreRefused) {
  const std::string base = Ur5eConfigText();
  const DatasetConfig five = ParseDatasetConfig(
      Replace(base, R"("space": "cartesian",)",
              R"("space": "cartesian", "reference_configuration": [0, 0, 0, 0, 0],)"),
      "ur5e-five.json");
  ExpectDatasetError([&] { const CoordinateMap map(five, RobotNamed("ur5e")); },
                     {"ur5e-five.json", "reference_configuration has 5 angles", "6 joints"});
  DatasetConfig nan = ParseDatasetConfig(base, "ur5e-nan.json");
  nan.reference_configuration = Eigen::VectorXd::Constant(6, std::nan(""));
  ExpectDatasetError([&] { const CoordinateMap map(nan, RobotNamed("ur5e")); },
                     {"ur5e-nan.json", "reference_configuration is not finite"});
}

// The shipped UR5e config: the whole grid (IK only, no solve) and both evaluation sets turn no
// joint by more than pi, and every task still reaches its poses.
TEST(CoordinateMap, ShippedUr5eTasksTurnNoJointMoreThanPi) {
  const dynamics::Robot& robot = RobotNamed("ur5e");
  const DatasetConfig config = ReadDatasetConfig(DatasetConfigDirectory() + "/ur5e.json");
  const CoordinateMap map(config, robot);
  dynamics::Data data(robot.model);
  auto position = [&](const Eigen::VectorXd& q) {
    dynamics::ForwardKinematics(robot.model, data, q);
    return Eigen::Vector3d(dynamics::ToolPose(robot.model, data).translation());
  };
  const GridExpansion grid = ExpandGrid(config, robot);
  EXPECT_EQ(grid.tasks.size(), 486u);
  for (const auto& [name, set] : {std::pair<const char*, GridExpansion>{"grid", grid},
                                  {"inside", DrawEvaluationSet(config, robot, config.inside)},
                                  {"outside", DrawEvaluationSet(config, robot, config.outside)}}) {
    ASSERT_FALSE(set.tasks.empty()) << name;
    for (const GridTask& t : set.tasks) {
      SCOPED_TRACE(testing::Message() << name << " task " << t.index);
      const double turn = (t.task.qf - t.task.q0).cwiseAbs().maxCoeff();
      EXPECT_LE(turn, kPi) << "q0 " << t.task.q0.transpose() << "\nqf " << t.task.qf.transpose();
      ExpectNearest(robot.model, t.task.q0, map.reference());
      EXPECT_LT((position(t.task.q0) - t.start_coordinates).norm(), 1e-9);
      EXPECT_LT((position(t.task.qf) - t.goal_coordinates).norm(), 1e-9);
    }
  }
}

}  // namespace
}  // namespace ecotraj::ocp
