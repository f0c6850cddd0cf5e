// A short end-to-end `ecotraj reproduce` on a tiny pendulum config: every stage runs and writes
// its tables (and plots when gnuplot is installed), the residual models' boundary error is at
// machine precision, and unknown systems are refused.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "ecotraj/experiments/common/report.h"
#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli {
namespace {

namespace fs = std::filesystem;

std::vector<std::vector<std::string>> ReadCsv(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

TEST(Reproduce, TinyPendulumChainRunsEveryStage) {
  const fs::path dir =
      fs::temp_directory_path() / ("ecotraj_reproduce_" + std::to_string(::getpid()));
  fs::create_directories(dir / "configs");
  std::ofstream(dir / "configs" / "pendulum.json") << R"({
    "format": "ecotraj-dataset-config", "version": 1, "system": "pendulum", "robot": "pendulum",
    "sample_rate_hz": 20, "tf_s": {"range": [1.0, 1.5], "samples": 2}, "space": "joint",
    "start": [{"range": ["-pi/4", "pi/4"], "samples": 3}],
    "goal": [{"range": ["-pi/4", "pi/4"], "samples": 3}],
    "requirements": [{"type": "not_equal", "index": 0}],
    "evaluation": {"inside": {"count": 4, "seed": 1},
                   "outside": {"count": 4, "seed": 2, "margin": "pi/4", "tf_margin_s": 0.25}}})";
  const testing::CliResult r =
      testing::RunCli({"reproduce", "pendulum", "--out", (dir / "out").string(), "--configs",
                       (dir / "configs").string(), "--quick", "--bc-tasks", "200", "--al-k", "2",
                       "--threads", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path results = dir / "out" / "pendulum" / "results";
  for (const char* name : {"datasets", "training", "savings", "ablation", "boundary", "timing",
                           "refine", "active_learning"}) {
    EXPECT_TRUE(fs::exists(results / (std::string(name) + ".csv"))) << name;
    EXPECT_TRUE(fs::exists(results / (std::string(name) + ".md"))) << name;
  }
  EXPECT_NE(r.out.find("Table III"), std::string::npos);
  if (!experiments::FindGnuplot().empty()) {
    for (const char* png : {"savings_violin.png", "savings.png", "timing.png", "refine.png",
                            "example_inside.png", "example_outside.png"}) {
      EXPECT_TRUE(fs::exists(results / png)) << png;
    }
  }
  // Boundary table: model,set,tasks,planned,max,mean,target; residual models at 1e-12.
  const auto rows = ReadCsv(results / "boundary.csv");
  ASSERT_EQ(rows.size(), 9u);
  for (size_t k = 1; k < rows.size(); ++k) {
    const double worst = std::stod(rows[k][4]);
    if (rows[k][0].rfind("naive", 0) == 0) {
      EXPECT_GT(worst, 1e-6) << rows[k][0];
    } else {
      EXPECT_LE(worst, 1e-12) << rows[k][0];
    }
  }
  // A second run reuses the dataset and the models.
  const testing::CliResult again =
      testing::RunCli({"reproduce", "pendulum", "--out", (dir / "out").string(), "--configs",
                       (dir / "configs").string(), "--quick", "--bc-tasks", "50", "--al-k", "0"});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.err.find("training nn"), std::string::npos) << again.err;
  fs::remove_all(dir);
}

TEST(Reproduce, RefusesAnUnknownSystem) {
  const testing::CliResult r = testing::RunCli({"reproduce", "robot9", "--out", "/tmp/x"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown system 'robot9'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace ecotraj::cli
