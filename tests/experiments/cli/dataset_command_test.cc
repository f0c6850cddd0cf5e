// `ecotraj dataset` from the command line: a tiny end-to-end run whose files hold what
// experiments/datasets/README.md says (the columns, one row per sample from t = 0 to tf at the
// rate, the tasks of the grid and of the evaluation sets inside and outside the training ranges,
// residual = q - prior vanishing at both ends, optima below the prior and verified), the same
// files for any number of threads and from merged shards, and the refusal of bad input with exit
// status 1 and a message naming the problem.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/common/files.h"
#include "tests/common/json.h"
#include "tests/common/scoped_env.h"
#include "tests/common/tables.h"
#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;
using Result = testing::CliResult;

constexpr double kRateHz = 20.0, kPi = M_PI, kMargin = 0.3;

// The training ranges: q0 in [-pi/4, pi/4], qf in [-pi/8, pi/8], tf = 1 s.
const char* kConfig = R"({
  "format": "ecotraj-dataset-config", "version": 1, "system": "pendulum", "robot": "pendulum",
  "sample_rate_hz": 20, "tf_s": {"range": [1.0, 1.0], "samples": 1}, "space": "joint",
  "start": [{"range": ["-pi/4", "pi/4"], "samples": 2}],
  "goal": [{"range": ["-pi/8", "pi/8"], "samples": 2}],
  "evaluation": {"inside": {"count": 3, "seed": 1},
                 "outside": {"count": 3, "seed": 2, "margin": 0.3}}})";

class CliDataset : public ::testing::Test {
 protected:
  void SetUp() override { test::WriteBytes(dir_.path() / "tiny.json", kConfig); }
  std::string Config() const { return dir_ / "tiny.json"; }
  test::TempDir dir_{"cli_dataset"};
};

struct Task {
  double q0, qf, tf;
};

// The files of one set against the README's format; returns the tasks in meta.json order.
std::vector<Task> ExpectDatasetFiles(const fs::path& dir, int trajectories) {
  SCOPED_TRACE(dir.string());
  const nlohmann::json meta = test::ParseJson(test::ReadBytes(dir / "meta.json"));
  EXPECT_EQ(meta["format"], "ecotraj-dataset");
  EXPECT_EQ(meta["system"], "pendulum");
  EXPECT_EQ(meta["robot"]["name"], "pendulum");
  EXPECT_EQ(meta["counts"]["trajectories"], trajectories);
  EXPECT_EQ(meta["counts"]["failed"], 0);
  EXPECT_TRUE(meta["failures"].empty());
  const double threshold = meta["solver"]["max_terminal_position_error"];
  std::vector<Task> tasks;
  for (const nlohmann::json& t : meta["trajectories"]) {
    EXPECT_EQ(t["traj"], static_cast<int>(tasks.size()));
    EXPECT_EQ(t["status"], "converged");
    EXPECT_LT(t["energy_j"].get<double>(), t["prior_energy_j"].get<double>());
    EXPECT_TRUE(t["verification"]["integrated"].get<bool>());
    EXPECT_LE(t["verification"]["terminal_position_error"].get<double>(), threshold);
    tasks.push_back({t["q0"][0], t["qf"][0], t["tf"]});
  }
  EXPECT_EQ(tasks.size(), static_cast<std::size_t>(trajectories));

  const test::NumericTable csv = test::ToNumbers(test::ReadCsvFile(dir / "samples.csv"));
  EXPECT_EQ(csv.header, (std::vector<std::string>{"traj", "xi", "t", "tf", "q0_1", "qf_1", "q_1",
                                                  "prior_1", "residual_1"}));
  if (csv.header.size() != 9) return tasks;
  std::size_t row = 0;
  for (std::size_t j = 0; j < tasks.size(); ++j) {
    const Task& task = tasks[j];
    // Samples at k / rate and at tf itself.
    const int steps = static_cast<int>(std::ceil(task.tf * kRateHz - 1e-9));
    EXPECT_EQ(meta["trajectories"][j]["samples"], steps + 1) << "trajectory " << j;
    for (int k = 0; k <= steps; ++k, ++row) {
      if (row >= csv.rows.size()) {
        ADD_FAILURE() << "samples.csv ends at trajectory " << j << " sample " << k;
        return tasks;
      }
      const std::vector<double>& r = csv.rows[row];
      const std::string where = "trajectory " + std::to_string(j) + " sample " + std::to_string(k);
      EXPECT_EQ(r[0], static_cast<double>(j)) << where;
      EXPECT_EQ(r[2], k == steps ? task.tf : k / kRateHz) << where;
      EXPECT_NEAR(r[1], r[2] / task.tf, 1e-15) << where;
      EXPECT_EQ(r[3], task.tf) << where;
      EXPECT_EQ(r[4], task.q0) << where;
      EXPECT_EQ(r[5], task.qf) << where;
      EXPECT_EQ(r[7] + r[8], r[6]) << where << ": prior + residual is not q";
      if (k == 0 || k == steps) {
        EXPECT_EQ(r[8], 0.0) << where << ": the residual at the ends";
        EXPECT_NEAR(r[6], k == 0 ? task.q0 : task.qf, 1e-12) << where;
      }
    }
  }
  EXPECT_EQ(row, csv.rows.size());
  EXPECT_EQ(meta["counts"]["samples"], static_cast<int>(csv.rows.size()));
  return tasks;
}

bool Inside(double x, double lo, double hi) { return x >= lo && x <= hi; }

TEST_F(CliDataset, GeneratesTheGridAndBothEvaluationSets) {
  const fs::path out = dir_.path() / "data";
  const Result r = RunCli({"dataset", "--robot", "pendulum", "--config", Config(), "--out",
                           out.string(), "--threads", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("pendulum grid: 4 trajectories, 84 samples, 0 failed"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("pendulum inside: 3 trajectories, 63 samples, 0 failed"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("pendulum outside: 3 trajectories, 63 samples, 0 failed"), std::string::npos)
      << r.out;
  EXPECT_TRUE(fs::exists(out / "inside" / "samples.csv"));
  EXPECT_TRUE(fs::exists(out / "outside" / "meta.json"));

  // The grid: every (start, goal) of {-pi/4, pi/4} x {-pi/8, pi/8}, in grid order.
  const std::vector<Task> grid = ExpectDatasetFiles(out, 4);
  ASSERT_EQ(grid.size(), 4u);
  for (std::size_t j = 0; j < 4; ++j) {
    EXPECT_DOUBLE_EQ(grid[j].q0, j < 2 ? -kPi / 4 : kPi / 4) << j;
    EXPECT_DOUBLE_EQ(grid[j].qf, j % 2 ? kPi / 8 : -kPi / 8) << j;
    EXPECT_EQ(grid[j].tf, 1.0);
  }
  // Inside: within the training ranges; outside: the ranges widened by the margin, at least one
  // coordinate beyond the training range.
  for (const Task& t : ExpectDatasetFiles(out / "inside", 3)) {
    EXPECT_TRUE(Inside(t.q0, -kPi / 4, kPi / 4)) << t.q0;
    EXPECT_TRUE(Inside(t.qf, -kPi / 8, kPi / 8)) << t.qf;
    EXPECT_EQ(t.tf, 1.0);
  }
  for (const Task& t : ExpectDatasetFiles(out / "outside", 3)) {
    EXPECT_TRUE(Inside(t.q0, -kPi / 4 - kMargin, kPi / 4 + kMargin)) << t.q0;
    EXPECT_TRUE(Inside(t.qf, -kPi / 8 - kMargin, kPi / 8 + kMargin)) << t.qf;
    EXPECT_FALSE(Inside(t.q0, -kPi / 4, kPi / 4) && Inside(t.qf, -kPi / 8, kPi / 8))
        << t.q0 << " " << t.qf << " is inside the training ranges";
    EXPECT_EQ(t.tf, 1.0);
  }
}

TEST_F(CliDataset, ThreadsAndMergedShardsGiveTheSameFiles) {
  const auto files = [](const fs::path& dir) {
    return test::ReadBytes(dir / "samples.csv") + test::ReadBytes(dir / "meta.json");
  };
  const std::string one = dir_ / "one", two = dir_ / "two";
  ASSERT_EQ(RunCli({"dataset", "--robot", "pendulum", "--config", Config(), "--out", one, "--sets",
                    "grid", "--threads", "1"})
                .code,
            0);
  ASSERT_EQ(RunCli({"dataset", "--robot", "pendulum", "--config", Config(), "--out", two, "--sets",
                    "grid", "--threads", "2"})
                .code,
            0);
  EXPECT_EQ(files(one), files(two));
  for (const char* shard : {"0/2", "1/2"}) {
    const Result r =
        RunCli({"dataset", "--robot", "pendulum", "--config", Config(), "--out",
                dir_ / ("shard" + std::string(1, shard[0])), "--sets", "grid", "--shard", shard});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("pendulum grid: 2 trajectories, 42 samples, 0 failed"), std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("partial (shard)"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir_.path() / ("shard" + std::string(1, shard[0])) / "samples.csv"));
  }
  const std::string merged = dir_ / "merged";
  const Result m =
      RunCli({"dataset", "--robot", "pendulum", "--config", Config(), "--out", merged, "--sets",
              "grid", "--merge", (dir_ / "shard0") + "," + (dir_ / "shard1")});
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_NE(m.out.find("0 solved in this run"), std::string::npos) << m.out;
  EXPECT_EQ(files(merged), files(one));
}

TEST_F(CliDataset, SlurmArrayShardsMatchTheExplicitOnes) {
  // Array tasks 5 and 6 of --array=5-6 are shards 0/2 and 1/2.
  test::ScopedEnv min("SLURM_ARRAY_TASK_MIN", "5"), count("SLURM_ARRAY_TASK_COUNT", "2");
  test::ScopedEnv id("SLURM_ARRAY_TASK_ID");
  for (int shard = 0; shard < 2; ++shard) {
    ::setenv("SLURM_ARRAY_TASK_ID", std::to_string(5 + shard).c_str(), 1);
    const std::string slurm = dir_ / ("slurm" + std::to_string(shard));
    const std::string explicit_dir = dir_ / ("explicit" + std::to_string(shard));
    const Result a = RunCli({"dataset", "--robot", "pendulum", "--config", Config(), "--out", slurm,
                             "--sets", "grid", "--shard", "slurm"});
    const Result b =
        RunCli({"dataset", "--robot", "pendulum", "--config", Config(), "--out", explicit_dir,
                "--sets", "grid", "--shard", std::to_string(shard) + "/2"});
    ASSERT_EQ(a.code, 0) << a.err;
    ASSERT_EQ(b.code, 0) << b.err;
    EXPECT_NE(a.out.find("partial (shard)"), std::string::npos) << a.out;
    const std::string entry = "traj_00000" + std::to_string(shard) + ".json";
    EXPECT_EQ(test::ReadBytes(fs::path(slurm) / ".partial" / entry),
              test::ReadBytes(fs::path(explicit_dir) / ".partial" / entry));
  }
  auto refused = [&](const char* value, const std::string& message) {
    ::setenv("SLURM_ARRAY_TASK_ID", value, 1);
    EXPECT_TRUE(testing::Refused(RunCli({"dataset", "--robot", "pendulum", "--config", Config(),
                                         "--out", dir_ / "refused", "--shard", "slurm"}),
                                 1, message));
    EXPECT_FALSE(fs::exists(dir_.path() / "refused"));
  };
  refused("7",
          "SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN = 2 is not in [0, "
          "SLURM_ARRAY_TASK_COUNT = 2)");
  refused("4", "SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN = -1 is not in [0,");
  refused("5x", "SLURM_ARRAY_TASK_ID = '5x' is not an integer in [0, 1000000]");
  refused("", "SLURM_ARRAY_TASK_ID is not set (run inside a Slurm job array");
}

TEST_F(CliDataset, RefusesBadInput) {
  const std::string config = Config();
  const std::string out = dir_ / "data";
  auto refused = [](const Result& r, int code, const std::string& message) {
    EXPECT_TRUE(testing::Refused(r, code, message));
  };
  refused(RunCli({"dataset", "--robot", "pendulum", "--config", config, "--out", out, "--shard",
                  "3/2"}),
          1, "--shard '3/2'");
  refused(RunCli({"dataset", "--robot", "pendulum", "--config", config, "--out", out, "--sets",
                  "grid,all"}),
          1, "unknown set 'all'");
  refused(
      RunCli({"dataset", "--robot", "pendulum", "--config", config, "--out", out, "--sets", ""}), 1,
      "--sets is empty (give one or more of grid, inside, outside)");
  refused(RunCli({"dataset", "--robot", "pendulum", "--config", config, "--out", out, "--sets",
                  "grid,,inside"}),
          1, "unknown set ''");
  // A config value outside its domain is refused by name.
  const std::string text = test::ReadBytes(config);
  const size_t brace = text.find('{');
  ASSERT_NE(brace, std::string::npos);
  const std::string negative = dir_ / "negative.json";
  test::WriteBytes(negative, text.substr(0, brace + 1) + R"("max_terminal_position_error": -1, )" +
                                 text.substr(brace + 1));
  refused(RunCli({"dataset", "--robot", "pendulum", "--config", negative, "--out", out}), 1,
          "max_terminal_position_error = -1 must be > 0 (rad)");
  EXPECT_FALSE(std::filesystem::exists(out));
  refused(RunCli({"dataset", "--robot", "pendulum", "--config", dir_ / "none.json", "--out", out}),
          1, "cannot open dataset config");
  refused(RunCli({"dataset", "--robot", "scara", "--config", config, "--out", out}), 1,
          "the scara has 2 joints");
  test::WriteBytes(dir_.path() / "file", "x");
  refused(RunCli({"dataset", "--robot", "pendulum", "--config", config, "--out", dir_ / "file/sub",
                  "--sets", "grid"}),
          1, "cannot create output directory");
}

}  // namespace
}  // namespace ecotraj::cli
