// Grids of dataset configs (ocp/dataset/grid.h): the pendulum and SCARA grids in our own
// enumeration's order, the UR5e Cartesian grid through our forward kinematics, unreachable poses
// skipped with the reason, and grids that do not fit the robot or keep no task.
#include "ecotraj/ocp/dataset/grid.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/ur_kinematics.h"
#include "tests/ocp/dataset/dataset_test_util.h"

namespace ecotraj::ocp {
namespace {

using namespace dataset_test;

void ExpectTasks(const GridExpansion& grid, const std::vector<ExpectedTask>& expected) {
  ASSERT_EQ(grid.tasks.size(), expected.size());
  for (size_t k = 0; k < expected.size(); ++k) {
    SCOPED_TRACE(testing::Message() << "task " << k);
    const GridTask& t = grid.tasks[k];
    EXPECT_EQ(t.index, static_cast<int>(k));
    EXPECT_EQ(t.task.tf, expected[k].tf);
    ASSERT_EQ(t.task.q0.size(), static_cast<Eigen::Index>(expected[k].q0.size()));
    for (size_t i = 0; i < expected[k].q0.size(); ++i) {
      EXPECT_NEAR(t.task.q0(i), expected[k].q0[i], 1e-12);
      EXPECT_NEAR(t.task.qf(i), expected[k].qf[i], 1e-12);
    }
    EXPECT_EQ(t.start_coordinates, t.task.q0);
    EXPECT_EQ(t.goal_coordinates, t.task.qf);
  }
}

TEST(Grid, JointGridsInEnumerationOrder) {
  const DatasetConfig pendulum = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const GridExpansion p = ExpandGrid(pendulum, RobotNamed("pendulum"));
  EXPECT_EQ(p.pairs_considered, 2 * 4 * 4);
  EXPECT_EQ(p.pairs_filtered, 2 * 4 * 4 - 8);
  EXPECT_TRUE(p.skipped.empty());
  ExpectTasks(p, ExpectedPendulumTasks(4, 1.33));

  const GridExpansion s =
      ExpandGrid(ParseDatasetConfig(kScaraDatasetConfig, "scara-test.json"), RobotNamed("scara"));
  EXPECT_EQ(s.pairs_considered, 2 * 4);
  EXPECT_EQ(s.pairs_filtered, 4);
  ExpectTasks(s, ExpectedScaraTasks());
}

// ---- UR5e Cartesian grid ------------------------------------------------------------------

double Wrap(double a) { return std::remainder(a, 2 * kPi); }

TEST(Grid, Ur5eCartesianGridReachesItsTargets) {
  const DatasetConfig config = ParseDatasetConfig(Ur5eConfigText(), "ur5e-test.json");
  const dynamics::Robot& robot = RobotNamed("ur5e");
  ASSERT_EQ(robot.model.nv(), 6);
  const GridExpansion grid = ExpandGrid(config, robot);
  EXPECT_TRUE(grid.skipped.empty());
  const std::vector<double> x = Linspace(0.3, 0.5, 2), y = Linspace(-0.5, 0.0, 2),
                            z = Linspace(0.0, 0.5, 2);
  const std::vector<ExpectedTask> expected =
      EnumerateGrid({2.5, 3.0}, {x, y, z}, {x, y, z}, [](const auto& s, const auto& g) {
        double l1 = 0;
        for (int i = 0; i < 3; ++i) l1 += std::abs(g[i] - s[i]);
        return Greater(l1, 0.1) && Greater(g[2] - s[2], 0.0);
      });
  ASSERT_EQ(grid.tasks.size(), expected.size());
  EXPECT_EQ(grid.pairs_considered, 2 * 8 * 8);

  Eigen::Matrix3d down;  // rpy (pi, 0, 0): x stays, y and z flip
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const dynamics::UrGeometry geometry = dynamics::UrGeometry::Ur5e();
  dynamics::Data data(robot.model);
  for (size_t k = 0; k < grid.tasks.size(); ++k) {
    const GridTask& t = grid.tasks[k];
    SCOPED_TRACE(testing::Message() << "task " << k);
    EXPECT_EQ(t.index, static_cast<int>(k));
    EXPECT_EQ(t.task.tf, expected[k].tf);
    for (int side = 0; side < 2; ++side) {
      const Eigen::VectorXd& q = side == 0 ? t.task.q0 : t.task.qf;
      const Eigen::VectorXd& target = side == 0 ? t.start_coordinates : t.goal_coordinates;
      const std::vector<double>& grid_point = side == 0 ? expected[k].q0 : expected[k].qf;
      ASSERT_EQ(q.size(), 6);
      ASSERT_EQ(target.size(), 3);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(target(i), grid_point[i], 1e-12);
      dynamics::ForwardKinematics(robot.model, data, q);
      const Eigen::Isometry3d pose = dynamics::ToolPose(robot.model, data);
      EXPECT_LT((pose.translation() - target).cwiseAbs().maxCoeff(), 1e-9)
          << (side == 0 ? "q0" : "qf") << " reaches " << pose.translation().transpose()
          << " instead of " << target.transpose();
      EXPECT_LT((pose.linear() - down).cwiseAbs().maxCoeff(), 1e-9)
          << (side == 0 ? "q0" : "qf") << " orientation\n"
          << pose.linear();
      for (int i = 0; i < 6; ++i) {
        EXPECT_GE(q(i), robot.model.limits[i].lower);
        EXPECT_LE(q(i), robot.model.limits[i].upper);
      }
      // Branch right-down-noflip (== righty-below-noflip), by the sign conventions of
      // ur_kinematics.h: theta3 < 0, theta5 >= 0, theta1 = atan2(p5y, p5x) + pi/2 - acos(d4 / r)
      // with p5 the wrist centre in the DH base frame.
      EXPECT_LT(q(2), 0.0) << "elbow not down";
      EXPECT_GE(q(4), 0.0) << "wrist flipped";
      const Eigen::Isometry3d dh = dynamics::UrForwardKinematics(geometry, q.head<6>());
      const Eigen::Vector3d p5 = dh.translation() - geometry.d6 * dh.linear().col(2);
      const double r = std::hypot(p5.x(), p5.y());
      const double acos1 = std::acos(geometry.d4 / r);
      const double base = std::atan2(p5.y(), p5.x()) + kPi / 2;
      EXPECT_NEAR(Wrap(q(0) - (base - acos1)), 0.0, 1e-9) << "shoulder not right";
      EXPECT_GT(std::abs(Wrap(q(0) - (base + acos1))), 1e-3) << "shoulder ambiguous";
    }
  }
}

TEST(Grid, Ur5eUnreachablePoseIsSkipped) {
  // Start x in {0.4, 2.0} m: the poses at x = 2.0 are out of reach (UR5e reach ~0.85 m).
  const DatasetConfig config = ParseDatasetConfig(
      Ur5eConfigText(R"({"range": [0.4, 2.0], "samples": 2})"), "ur5e-unreachable.json");
  const dynamics::Robot& robot = RobotNamed("ur5e");
  const GridExpansion grid = ExpandGrid(config, robot);
  // The 4 start poses at x = 2.0 (y, z on a 2 x 2 grid) are skipped, each with its reason.
  ASSERT_EQ(grid.skipped.size(), 4u);
  for (const std::string& why : grid.skipped) {
    EXPECT_NE(why.find("start"), std::string::npos) << why;
    EXPECT_NE(why.find("unreachable"), std::string::npos) << why;
    EXPECT_NE(why.find("2 "), std::string::npos) << why;  // the x coordinate, "(2 ..."
  }
  const std::vector<double> y = Linspace(-0.5, 0.0, 2), z = Linspace(0.0, 0.5, 2),
                            x = Linspace(0.3, 0.5, 2);
  const std::vector<ExpectedTask> expected =
      EnumerateGrid({2.5, 3.0}, {{0.4}, y, z}, {x, y, z}, [](const auto& s, const auto& g) {
        double l1 = 0;
        for (int i = 0; i < 3; ++i) l1 += std::abs(g[i] - s[i]);
        return Greater(l1, 0.1) && Greater(g[2] - s[2], 0.0);
      });
  EXPECT_EQ(grid.tasks.size(), expected.size());
  for (const GridTask& t : grid.tasks) EXPECT_EQ(t.start_coordinates(0), 0.4);
}

// ---- bad input ----------------------------------------------------------------------------

TEST(Grid, BadInputIsRefusedWithAMessage) {
  const std::string good = PendulumConfigText(3);
  const dynamics::Robot& pendulum = RobotNamed("pendulum");
  // Requirements that no pair satisfies.
  ExpectDatasetError(
      [&] {
        const DatasetConfig c = ParseDatasetConfig(
            Replace(good, R"("value": "pi/16")", R"("value": 10)"), "empty.json");
        ExpandGrid(c, pendulum);
      },
      {"empty.json", "no task", "18 pairs", "18 removed"});
  // A 2-axis joint grid for the 1-joint pendulum.
  ExpectDatasetError(
      [&] {
        ExpandGrid(ParseDatasetConfig(kScaraDatasetConfig, "scara-on-pendulum.json"), pendulum);
      },
      {"scara-on-pendulum.json", "2 axes", "1 joints"});
}

}  // namespace
}  // namespace ecotraj::ocp
