// meta.json (ocp/dataset/meta_file.h): written with the documented keys in order, counts that
// follow from the records, records of every kind (written, failed, refused; joint and Cartesian)
// read back, and files that are not a dataset's meta file refused with the file's name.
#include "ecotraj/ocp/dataset/meta_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/ocp/dataset/dataset_test_util.h"

namespace ecotraj::ocp {
namespace {

using namespace dataset_test;
using Json = nlohmann::ordered_json;

std::vector<TrajectoryRecord> Records(const GridExpansion& grid) {
  std::vector<TrajectoryRecord> records;
  for (const GridTask& t : grid.tasks) {
    TrajectoryRecord r;
    r.traj = t.index;
    r.task = t.task;
    if (t.index == 1) {
      r.failure = "refused: test";  // no solver fields
    } else {
      r.solved = true;
      r.status = "converged";
      r.iterations = 10 + t.index;
      r.energy_j = 0.5 * t.index;
      r.prior_energy_j = 1.0 + t.index;
      r.verification.integrated = true;
      r.verification.terminal_position_error = 1e-8;
      r.verification.max_deviation = std::numeric_limits<double>::quiet_NaN();
      if (t.index == 2) {
        r.failure = "verification failed: test";
      } else {
        r.samples = 5 + t.index;
      }
    }
    records.push_back(r);
  }
  return records;
}

TEST(MetaFile, WrittenAndReadBack) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(3), "meta-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  const GridExpansion grid = ExpandGrid(config, robot);
  ASSERT_EQ(grid.tasks.size(), 4u);
  const DatasetIdentity identity = IdentityOf(config, robot, grid);
  const std::vector<TrajectoryRecord> records = Records(grid);
  TempDir dir("meta");
  const std::string path = MetaFilePath(dir.str());
  EXPECT_EQ(path, dir / "meta.json");
  WriteMetaFile(path, config, robot, identity, grid, records);

  const Json j = Json::parse(ReadBytes(path));
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"format", "version", "ecotraj_version", "system",
                                            "robot", "identity", "config", "solver", "counts",
                                            "skipped", "failures", "trajectories"}));
  EXPECT_EQ(j["format"], "ecotraj-dataset");
  EXPECT_EQ(j["config"], Json::parse(config.text));
  EXPECT_EQ(j["counts"]["trajectories"], 2);
  EXPECT_EQ(j["counts"]["samples"], 5 + 8);
  EXPECT_EQ(j["counts"]["failed"], 2);
  EXPECT_EQ(j["counts"]["grid_pairs"], grid.pairs_considered);
  EXPECT_EQ(j["failures"].size(), 2u);
  EXPECT_EQ(j["failures"][0]["traj"], 1);
  EXPECT_FALSE(j["trajectories"][1].contains("status")) << "a refused task has no solver fields";
  EXPECT_TRUE(j["trajectories"][0]["verification"]["max_deviation"].is_null());
  EXPECT_FALSE(j["trajectories"][0].contains("x0")) << "a joint grid has no Cartesian positions";

  const DatasetMeta meta = ReadMetaFile(path);
  EXPECT_EQ(meta.system, "pendulum");
  EXPECT_EQ(meta.robot, robot.name);
  EXPECT_EQ(meta.joints, robot.model.joint_names);
  EXPECT_EQ(meta.identity, identity);
  EXPECT_EQ(meta.trajectories, 2);
  EXPECT_EQ(meta.samples, 13);
  EXPECT_EQ(meta.failed, 2);
  ASSERT_EQ(meta.records.size(), records.size());
  for (size_t k = 0; k < records.size(); ++k) {
    SCOPED_TRACE(testing::Message() << "record " << k);
    const TrajectoryRecord& a = records[k];
    const TrajectoryRecord& b = meta.records[k];
    EXPECT_EQ(b.traj, a.traj);
    EXPECT_EQ(b.task.q0, a.task.q0);
    EXPECT_EQ(b.task.qf, a.task.qf);
    EXPECT_EQ(b.task.tf, a.task.tf);
    EXPECT_EQ(b.solved, a.solved);
    EXPECT_EQ(b.status, a.status);
    EXPECT_EQ(b.iterations, a.iterations);
    EXPECT_EQ(b.energy_j, a.energy_j);
    EXPECT_EQ(b.prior_energy_j, a.prior_energy_j);
    EXPECT_EQ(b.verification.integrated, a.verification.integrated);
    EXPECT_EQ(b.verification.terminal_position_error, a.verification.terminal_position_error);
    EXPECT_EQ(std::isnan(b.verification.max_deviation), a.solved);
    EXPECT_EQ(b.failure, a.failure);
    EXPECT_EQ(b.ok(), a.ok());
    EXPECT_EQ(b.samples, a.samples);
  }
  // Written again from what was read: the same bytes.
  TempDir again("meta_again");
  WriteMetaFile(MetaFilePath(again.str()), config, robot, meta.identity, grid, meta.records);
  EXPECT_EQ(ReadBytes(MetaFilePath(again.str())), ReadBytes(path));
}

TEST(MetaFile, CartesianRecordsKeepTheirPositions) {
  const DatasetConfig config = ParseDatasetConfig(Ur5eConfigText(), "ur5e-meta.json");
  const dynamics::Robot& robot = RobotNamed("ur5e");
  const GridExpansion grid = ExpandGrid(config, robot);
  TrajectoryRecord r;
  r.traj = 0;
  r.task = grid.tasks[0].task;
  r.start_coordinates = grid.tasks[0].start_coordinates;
  r.goal_coordinates = grid.tasks[0].goal_coordinates;
  r.failure = "refused: test";
  std::vector<TrajectoryRecord> records(grid.tasks.size(), r);
  for (size_t k = 0; k < records.size(); ++k) records[k].traj = static_cast<int>(k);
  TempDir dir("meta_ur5e");
  WriteMetaFile(MetaFilePath(dir.str()), config, robot, IdentityOf(config, robot, grid), grid,
                records);
  const DatasetMeta meta = ReadMetaFile(MetaFilePath(dir.str()));
  ASSERT_EQ(meta.records.size(), grid.tasks.size());
  EXPECT_EQ(meta.records[0].start_coordinates, grid.tasks[0].start_coordinates);
  EXPECT_EQ(meta.records[0].goal_coordinates, grid.tasks[0].goal_coordinates);
  EXPECT_EQ(meta.trajectories, 0);
  EXPECT_EQ(meta.failed, static_cast<int>(grid.tasks.size()));
}

TEST(MetaFile, NotADatasetMetaFileIsRefused) {
  TempDir dir("meta_bad");
  const std::string path = MetaFilePath(dir.str());
  ExpectDatasetError([&] { ReadMetaFile(path); }, {"cannot open", path});
  for (const std::string& bad :
       {std::string("{\"system\": \"pendulum\""), std::string("{\"system\": \"pendulum\"}"),
        std::string("[1, 2]"),
        std::string(R"({"format": "ecotraj-model", "version": 1, "system": "pendulum"})")}) {
    SCOPED_TRACE(bad);
    WriteBytes(path, bad);
    ExpectDatasetError([&] { ReadMetaFile(path); }, {path, "not a dataset meta file"});
  }
  // The joint count sizes the rows of samples.csv: bounded as a robot's movable joints.
  for (const size_t joints : {size_t{0}, size_t{65}}) {
    Json j = {{"format", "ecotraj-dataset"}, {"version", 1}, {"system", "pendulum"}};
    j["robot"] = {{"name", "pendulum"}, {"joints", std::vector<std::string>(joints, "j")}};
    WriteBytes(path, j.dump());
    ExpectDatasetError([&] { ReadMetaFile(path); },
                       {path, "robot.joints must list 1 to 64 joints"});
  }
}

}  // namespace
}  // namespace ecotraj::ocp
