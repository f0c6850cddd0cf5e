// Dataset identities (ocp/dataset/identity.h): equal for the same config, robot files and tasks;
// different when any of them changes, even by a byte of the config text.
#include "ecotraj/ocp/dataset/identity.h"

#include <gtest/gtest.h>

#include <string>

#include "ecotraj/dynamics/base/hash.h"
#include "tests/ocp/dataset/dataset_test_util.h"

namespace ecotraj::ocp {
namespace {

using namespace dataset_test;

TEST(DatasetIdentity, CoversConfigRobotFilesAndTasks) {
  const dynamics::Robot& robot = RobotNamed("pendulum");
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "a.json");
  const GridExpansion grid = ExpandGrid(config, robot);
  const DatasetIdentity id = IdentityOf(config, robot, grid);
  EXPECT_EQ(id, IdentityOf(ParseDatasetConfig(PendulumConfigText(), "b.json"), robot, grid))
      << "the file name is not part of it";
  EXPECT_EQ(id.config_hash, HashBytes(config.text));
  EXPECT_EQ(id.urdf_hash, HashBytes(ReadBytes(robot.urdf_path)));
  EXPECT_EQ(id.actuators_hash, HashBytes(ReadBytes(robot.actuator_path)));
  EXPECT_EQ(id.tasks, 8);

  const DatasetConfig spaced = ParseDatasetConfig(PendulumConfigText() + " ", "a.json");
  const DatasetIdentity other_text = IdentityOf(spaced, robot, ExpandGrid(spaced, robot));
  EXPECT_NE(id, other_text);
  EXPECT_EQ(id.tasks_hash, other_text.tasks_hash);

  GridExpansion moved = grid;
  moved.tasks[3].task.qf(0) = std::nextafter(moved.tasks[3].task.qf(0), 10.0);
  EXPECT_NE(id.tasks_hash, IdentityOf(config, robot, moved).tasks_hash);
  GridExpansion fewer = grid;
  fewer.tasks.pop_back();
  EXPECT_NE(id, IdentityOf(config, robot, fewer));

  EXPECT_NE(id, IdentityOf(config, RobotNamed("scara"), grid)) << "other robot files";
}

// A config that chooses other 2pi-equivalents (here a reference on the other side of the seam)
// is another dataset: both its text and its tasks differ, so an old directory is not reused.
TEST(DatasetIdentity, AnotherReferenceConfigurationIsAnotherDataset) {
  const dynamics::Robot& robot = RobotNamed("ur5e");
  const DatasetConfig config = ParseDatasetConfig(Ur5eConfigText(), "u.json");
  const DatasetIdentity id = IdentityOf(config, robot, ExpandGrid(config, robot));
  const DatasetConfig turned = ParseDatasetConfig(
      Replace(Ur5eConfigText(), R"("space": "cartesian",)",
              R"("space": "cartesian", "reference_configuration": ["-pi", 0, 0, 0, 0, 0],)"),
      "u.json");
  const GridExpansion turned_grid = ExpandGrid(turned, robot);
  const DatasetIdentity other = IdentityOf(turned, robot, turned_grid);
  EXPECT_NE(id.config_hash, other.config_hash);
  EXPECT_NE(id.tasks_hash, other.tasks_hash);
  EXPECT_EQ(id.tasks, other.tasks);
  EXPECT_NE(id, other);
}

}  // namespace
}  // namespace ecotraj::ocp
