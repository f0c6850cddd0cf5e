// Merging shards (ocp/dataset/merge.h): three shard directories merged give the files of one
// run; shards without a partial run, shards of different datasets and a target holding another
// dataset's partial run are refused before anything is copied.
#include "ecotraj/ocp/dataset/merge.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "ecotraj/ocp/dataset/generate.h"
#include "tests/ocp/dataset/dataset_test_util.h"

namespace ecotraj::ocp {
namespace {

using namespace dataset_test;

TEST(MergeShards, ShardsMergedGiveTheWhole) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  TempDir d0("shard0"), d1("shard1"), d2("shard2"), merged("merged");
  const int expected_computed[3] = {3, 3, 2};  // indices 0,3,6 / 1,4,7 / 2,5
  int total = 0;
  for (int i = 0; i < 3; ++i) {
    const TempDir& d = i == 0 ? d0 : i == 1 ? d1 : d2;
    const DatasetSummary s = Generate(config, robot, d.str(), 1, i, 3);
    EXPECT_FALSE(s.complete) << "shard " << i;
    EXPECT_EQ(s.computed, expected_computed[i]) << "shard " << i;
    EXPECT_FALSE(fs::exists(d / "samples.csv"));
    total += s.computed;
  }
  EXPECT_EQ(total, 8);
  MergeShards({d0.str(), d1.str(), d2.str()}, merged.str());
  const DatasetSummary s = Generate(config, robot, merged.str(), 2);
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.computed, 0) << "the merge holds every trajectory";
  EXPECT_EQ(s.trajectories, 8);
  ExpectSameFiles(ReadFiles(merged.str()), PendulumReference());
}

TEST(MergeShards, RefusesShardsOfNothingOrOfDifferentDatasets) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const DatasetConfig other = ParseDatasetConfig(PendulumConfigText(3), "other.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  TempDir d0("shard0"), d1("shard1"), empty("empty"), merged("merged");
  ASSERT_FALSE(Generate(config, robot, d0.str(), 1, 0, 2).complete);
  ASSERT_FALSE(Generate(other, robot, d1.str(), 1, 1, 2).complete);
  ExpectDatasetError(
      [&] {
        MergeShards({d0.str(), empty.str()}, merged.str());
      },
      {empty.str(), "no partial run"});
  ExpectDatasetError(
      [&] {
        MergeShards({d0.str(), d1.str()}, merged.str());
      },
      {d1.str(), "another dataset"});
  EXPECT_FALSE(fs::exists(merged / ".partial")) << "a refused merge wrote into the target";
  // A target holding a partial run of another dataset.
  ExpectDatasetError([&] { MergeShards({d0.str()}, d1.str()); },
                     {d1.str(), "another dataset than the shards"});
  EXPECT_EQ(PartialFiles(d1.str(), ".json"),
            (std::vector<std::string>{"traj_000001.json", "traj_000003.json"}));
}

}  // namespace
}  // namespace ecotraj::ocp
