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

}  // namespace
}  // namespace ecotraj::ocp
