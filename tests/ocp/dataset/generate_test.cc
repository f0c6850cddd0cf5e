// Generating datasets (ocp/dataset/generate.h): small pendulum and SCARA grids end to end with
// every samples.csv row checked against the cubic prior, byte-identical files for any number of
// threads, resuming after an interruption, and the refusal of invalid options, unwritable
// directories and directories holding another dataset.
#include "ecotraj/ocp/dataset/generate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/grid.h"
#include "tests/common/tables.h"
#include "tests/ocp/dataset/dataset_test_util.h"

namespace ecotraj::ocp {
namespace {

using namespace dataset_test;
using Json = nlohmann::ordered_json;

// samples.csv as numbers: the header, and rows as long as it whose every field is a number.
test::NumericTable ReadCsv(const std::string& bytes) {
  EXPECT_FALSE(bytes.empty());
  if (!bytes.empty()) {
    EXPECT_EQ(bytes.back(), '\n') << "samples.csv does not end with a newline";
  }
  return test::ToNumbers(test::ParseCsv(bytes));
}

std::string ExpectedHeader(int n) {
  std::string h = "traj,xi,t,tf";
  for (const char* name : {"q0", "qf", "q", "prior", "residual"}) {
    for (int i = 1; i <= n; ++i) h += std::string(",") + name + "_" + std::to_string(i);
  }
  return h;
}

uint64_t Bits(double x) {
  uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// Every check of samples.csv and meta.json against the expected tasks (in grid order).
void CheckDataset(const std::string& dir, const DatasetSummary& summary, int n, double rate,
                  const std::vector<ExpectedTask>& expected) {
  int expected_samples = 0;
  for (const ExpectedTask& t : expected) expected_samples += RowsPerTrajectory(t.tf, rate);
  const int expected_trajectories = static_cast<int>(expected.size());

  EXPECT_TRUE(summary.complete);
  EXPECT_EQ(summary.failed, 0);
  EXPECT_EQ(summary.trajectories, expected_trajectories);
  EXPECT_EQ(summary.samples, expected_samples);
  EXPECT_EQ(summary.computed, expected_trajectories);
  EXPECT_FALSE(fs::exists(fs::path(dir) / ".partial")) << "the partial store is left behind";

  const Json meta = Json::parse(ReadBytes((fs::path(dir) / "meta.json").string()));
  EXPECT_EQ(meta["counts"]["trajectories"].get<int>(), expected_trajectories);
  EXPECT_EQ(meta["counts"]["samples"].get<int>(), expected_samples);
  EXPECT_EQ(meta["counts"]["failed"].get<int>(), 0);
  EXPECT_EQ(meta["trajectories"].size(), expected.size());
  EXPECT_TRUE(meta["failures"].empty());

  const std::string bytes = ReadBytes((fs::path(dir) / "samples.csv").string());
  ASSERT_EQ(bytes.substr(0, bytes.find('\n')), ExpectedHeader(n));
  const test::NumericTable csv = ReadCsv(bytes);
  ASSERT_EQ(static_cast<int>(csv.header.size()), 4 + 5 * n);
  ASSERT_EQ(static_cast<int>(csv.rows.size()), expected_samples);

  const int kQ0 = 4, kQf = 4 + n, kQ = 4 + 2 * n, kPrior = 4 + 3 * n, kResidual = 4 + 4 * n;
  size_t row = 0;
  for (int traj = 0; traj < expected_trajectories; ++traj) {
    SCOPED_TRACE(testing::Message() << "trajectory " << traj);
    const ExpectedTask& task = expected[traj];
    const int rows = RowsPerTrajectory(task.tf, rate);
    double previous_t = -1.0;
    for (int k = 0; k < rows; ++k, ++row) {
      ASSERT_LT(row, csv.rows.size());
      const std::vector<double>& r = csv.rows[row];
      ASSERT_EQ(r[0], traj) << "row " << row << " belongs to another trajectory";
      const double xi = r[1], t = r[2], tf = r[3];
      EXPECT_NEAR(tf, task.tf, 1e-12);
      EXPECT_NEAR(t, xi * tf, 1e-12) << "row " << row;
      EXPECT_GT(t, previous_t) << "row " << row;
      previous_t = t;
      if (k == 0) {
        EXPECT_EQ(xi, 0.0);
        EXPECT_EQ(t, 0.0);
      }
      if (k == rows - 1) {
        EXPECT_EQ(xi, 1.0);
        EXPECT_EQ(t, tf);
      }
      const double blend = 3 * xi * xi - 2 * xi * xi * xi;
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(r[kQ0 + i], task.q0[i], 1e-12);
        EXPECT_NEAR(r[kQf + i], task.qf[i], 1e-12);
        const double q0 = r[kQ0 + i], qf = r[kQf + i];
        const double q = r[kQ + i], prior = r[kPrior + i], residual = r[kResidual + i];
        EXPECT_NEAR(prior, q0 + (qf - q0) * blend, 1e-12) << "row " << row << " joint " << i;
        EXPECT_EQ(Bits(prior + residual), Bits(q))
            << "row " << row << " joint " << i << ": " << prior << " + " << residual << " != " << q;
        if (xi == 0.0 || xi == 1.0) {
          EXPECT_EQ(residual, 0.0) << "row " << row << " joint " << i << " xi " << xi;
        }
      }
    }
  }
  EXPECT_EQ(row, csv.rows.size());
}

// ---- small grids end to end -----------------------------------------------------------------

TEST(GenerateDataset, PendulumSmallGridEndToEnd) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  const std::vector<ExpectedTask> expected = ExpectedPendulumTasks(4, 1.33);
  // The paper's pendulum grid: q0 in {-pi/12, pi/12} each with qf in {-pi/4, pi/4}, per tf.
  ASSERT_EQ(expected.size(), 8u);
  const GridExpansion grid = ExpandGrid(config, robot);
  EXPECT_EQ(grid.pairs_considered, 2 * 4 * 4);
  EXPECT_EQ(grid.pairs_filtered, 2 * 4 * 4 - 8);
  EXPECT_TRUE(grid.skipped.empty());
  TempDir dir("pendulum");
  GenerateOptions options;
  const DatasetSummary summary = GenerateDataset(config, robot, grid, dir.str(), options);
  // 4 x (ceil(20.0) + 1) + 4 x (ceil(26.6) + 1) samples.
  EXPECT_EQ(summary.samples, 4 * 21 + 4 * 28);
  CheckDataset(dir.str(), summary, 1, 20.0, expected);
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());
}

TEST(GenerateDataset, ScaraSmallGridEndToEnd) {
  const DatasetConfig config = ParseDatasetConfig(kScaraDatasetConfig, "scara-test.json");
  const dynamics::Robot& robot = RobotNamed("scara");
  const std::vector<ExpectedTask> expected = ExpectedScaraTasks();
  ASSERT_EQ(expected.size(), 4u);
  TempDir dir("scara");
  const DatasetSummary summary = Generate(config, robot, dir.str());
  EXPECT_EQ(summary.samples, 4 * 51);
  CheckDataset(dir.str(), summary, 2, 20.0, expected);
}

// ---- threads ------------------------------------------------------------------------------

TEST(GenerateDataset, SameBytesWithOneAndTwoThreads) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  TempDir dir("threads");
  const DatasetSummary s = Generate(config, RobotNamed("pendulum"), dir.str(), /*threads=*/2);
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.computed, 8);
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());  // the reference: 1 thread

  const DatasetConfig scara = ParseDatasetConfig(kScaraDatasetConfig, "scara-test.json");
  TempDir one("scara1"), two("scara2");
  Generate(scara, RobotNamed("scara"), one.str(), 1);
  Generate(scara, RobotNamed("scara"), two.str(), 2);
  ExpectSameFiles(ReadFiles(one.str()), ReadFiles(two.str()));
}

// ---- resume -------------------------------------------------------------------------------

TEST(GenerateDataset, ResumesAfterAnInterruption) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  TempDir dir("resume");
  // "Interrupted" after half of the work: shard 0/2 computes trajectories 0, 2, 4, 6.
  const DatasetSummary partial = Generate(config, robot, dir.str(), 1, 0, 2);
  EXPECT_FALSE(partial.complete);
  EXPECT_EQ(partial.computed, 4);
  EXPECT_FALSE(fs::exists(dir / "samples.csv"));
  EXPECT_FALSE(fs::exists(dir / "meta.json"));
  EXPECT_EQ(PartialFiles(dir.str(), ".json"),
            (std::vector<std::string>{"traj_000000.json", "traj_000002.json", "traj_000004.json",
                                      "traj_000006.json"}));
  const DatasetSummary rest = Generate(config, robot, dir.str(), 2);
  EXPECT_TRUE(rest.complete);
  EXPECT_EQ(rest.computed, 4) << "only the remaining trajectories are computed";
  EXPECT_EQ(rest.trajectories, 8);
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());
  // Running again on a finished directory computes nothing and leaves the files as they are.
  const DatasetSummary again = Generate(config, robot, dir.str());
  EXPECT_TRUE(again.complete);
  EXPECT_EQ(again.computed, 0);
  EXPECT_EQ(again.trajectories, 8);
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());
}

// ---- task farms ---------------------------------------------------------------------------

// A farm that solves the tasks in reverse order, through a copy of each result (as a farm of
// other processes returns them), and can fail after `fail_after` tasks or return a wrong index.
class ReverseFarm : public TaskFarm {
 public:
  int fail_after = -1;
  int wrong_index = -1;
  std::vector<int> seen;
  void Run(const std::vector<int>& todo, const std::function<FinishedTrajectory(int)>& solve_here,
           const std::function<void(FinishedTrajectory&&)>& finished) override {
    seen = todo;
    for (int k = static_cast<int>(todo.size()) - 1, done = 0; k >= 0; --k, ++done) {
      if (done == fail_after) throw DatasetError("worker lost");
      FinishedTrajectory f = solve_here(todo[k]);
      if (done == 0 && wrong_index >= 0) f.record.traj = wrong_index;
      finished(FinishedTrajectory(f));
    }
  }
};

TEST(GenerateDataset, AnyFarmOrderGivesTheSameBytes) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  TempDir dir("farm");
  ReverseFarm farm;
  GenerateOptions options;
  options.farm = &farm;
  int progress_calls = 0;
  options.progress = [&](int done, int total) {
    ++progress_calls;
    EXPECT_EQ(done, progress_calls);
    EXPECT_EQ(total, 8);
  };
  const dynamics::Robot& robot = RobotNamed("pendulum");
  const DatasetSummary s =
      GenerateDataset(config, robot, ExpandGrid(config, robot), dir.str(), options);
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.computed, 8);
  EXPECT_EQ(progress_calls, 8);
  EXPECT_EQ(farm.seen, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());
}

TEST(GenerateDataset, AFailingFarmKeepsWhatItFinishedAndTheNextRunCompletes) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  TempDir dir("farm_fail");
  ReverseFarm farm;
  farm.fail_after = 3;
  GenerateOptions options;
  options.farm = &farm;
  ExpectDatasetError(
      [&] { GenerateDataset(config, robot, ExpandGrid(config, robot), dir.str(), options); },
      {"worker lost"});
  EXPECT_FALSE(fs::exists(dir / "samples.csv"));
  EXPECT_FALSE(fs::exists(dir / "meta.json"));
  EXPECT_EQ(PartialFiles(dir.str(), ".json"),
            (std::vector<std::string>{"traj_000005.json", "traj_000006.json", "traj_000007.json"}));
  ReverseFarm rest;
  options.farm = &rest;
  const DatasetSummary s =
      GenerateDataset(config, robot, ExpandGrid(config, robot), dir.str(), options);
  EXPECT_EQ(rest.seen, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(s.computed, 5);
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());
}

TEST(GenerateDataset, AFarmReturningATaskNotLeftToSolveIsAnError) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  for (int wrong : {8, 100}) {
    TempDir dir("farm_wrong");
    ReverseFarm farm;
    farm.wrong_index = wrong;
    GenerateOptions options;
    options.farm = &farm;
    ExpectDatasetError(
        [&] { GenerateDataset(config, robot, ExpandGrid(config, robot), dir.str(), options); },
        {"task farm returned task " + std::to_string(wrong)});
    EXPECT_FALSE(fs::exists(dir / "meta.json"));
  }
  // A task returned twice.
  class TwiceFarm : public TaskFarm {
    void Run(const std::vector<int>& todo, const std::function<FinishedTrajectory(int)>& solve_here,
             const std::function<void(FinishedTrajectory&&)>& finished) override {
      FinishedTrajectory f = solve_here(todo[0]);
      finished(FinishedTrajectory(f));
      finished(std::move(f));
    }
  } twice;
  TempDir dir("farm_twice");
  GenerateOptions options;
  options.farm = &twice;
  ExpectDatasetError(
      [&] { GenerateDataset(config, robot, ExpandGrid(config, robot), dir.str(), options); },
      {"task farm returned task 0"});
}

// ---- bad input ----------------------------------------------------------------------------

TEST(GenerateDataset, InvalidOptionsAndUnwritableDirectoriesAreRefused) {
  const std::string good = PendulumConfigText(3);
  const dynamics::Robot& pendulum = RobotNamed("pendulum");
  const DatasetConfig config = ParseDatasetConfig(good, "good.json");
  const GridExpansion grid = ExpandGrid(config, pendulum);
  ASSERT_EQ(grid.tasks.size(), 4u);  // q0 = 0 with qf = -pi/4, pi/4, per tf
  TempDir tmp("unwritable");
  WriteBytes(tmp / "file", "not a directory");
  for (const std::string& out : {tmp / "file/dataset", std::string("/proc/ecotraj_dataset_test")}) {
    ExpectDatasetError([&] { GenerateDataset(config, pendulum, grid, out, GenerateOptions{}); },
                       {"cannot create output directory", out});
  }
  // Invalid options.
  GenerateOptions bad_shard;
  bad_shard.shard_index = 2;
  bad_shard.shard_count = 2;
  ExpectDatasetError([&] { GenerateDataset(config, pendulum, grid, tmp / "x", bad_shard); },
                     {"shard"});
  bad_shard.shard_index = -1;
  ExpectDatasetError([&] { GenerateDataset(config, pendulum, grid, tmp / "x", bad_shard); },
                     {"shard"});
  GenerateOptions no_threads;
  no_threads.threads = 0;
  ExpectDatasetError([&] { GenerateDataset(config, pendulum, grid, tmp / "x", no_threads); },
                     {"threads"});
  EXPECT_FALSE(fs::exists(tmp / "x")) << "invalid options touched the directory";
}

TEST(GenerateOptions, IsValid) {
  std::string why;
  EXPECT_TRUE(GenerateOptions{}.IsValid(&why)) << why;
  GenerateOptions o;
  o.threads = 4;
  o.shard_index = 2;
  o.shard_count = 3;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  EXPECT_TRUE(o.IsValid(nullptr));
  for (const auto& [threads, index, count, fragment] :
       {std::tuple{0, 0, 1, "threads"}, std::tuple{1, 3, 3, "shard 3/3"},
        std::tuple{1, -1, 3, "shard -1/3"}, std::tuple{1, 0, 0, "shard 0/0"}}) {
    o.threads = threads;
    o.shard_index = index;
    o.shard_count = count;
    why.clear();
    EXPECT_FALSE(o.IsValid(&why)) << fragment;
    EXPECT_NE(why.find(fragment), std::string::npos) << why;
  }
}

TEST(GenerateDataset, DirectoryOfAnotherDatasetIsRefusedAndUntouched) {
  const dynamics::Robot& pendulum = RobotNamed("pendulum");
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(3), "good.json");
  // A directory holding another dataset (finished, or a partial run) is refused and untouched.
  const DatasetConfig other = ParseDatasetConfig(PendulumConfigText(3, "1.2"), "other.json");
  TempDir dir("another");
  ASSERT_TRUE(Generate(config, pendulum, dir.str()).complete);
  const Files before = ReadFiles(dir.str());
  ExpectDatasetError([&] { Generate(other, pendulum, dir.str()); }, {dir.str(), "another dataset"});
  ExpectSameFiles(ReadFiles(dir.str()), before);
  EXPECT_FALSE(fs::exists(dir / ".partial"));

  TempDir partial("another_partial");
  ASSERT_FALSE(Generate(config, pendulum, partial.str(), 1, 0, 2).complete);
  const std::string manifest = ReadBytes(partial / ".partial/manifest.json");
  const std::vector<std::string> entries = PartialFiles(partial.str(), ".json");
  ExpectDatasetError([&] { Generate(other, pendulum, partial.str()); },
                     {partial.str(), "partial run of another dataset"});
  EXPECT_EQ(ReadBytes(partial / ".partial/manifest.json"), manifest);
  EXPECT_EQ(PartialFiles(partial.str(), ".json"), entries);
  EXPECT_FALSE(fs::exists(partial / "samples.csv"));
}

}  // namespace
}  // namespace ecotraj::ocp
