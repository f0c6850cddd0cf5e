// `ecotraj dataset` and `ecotraj train` from the command line: a tiny end-to-end run and the
// refusal of bad input with exit status 1 and a message naming the problem.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli {
namespace {

using testing::RunCli;
using Result = testing::CliResult;

class CliDataset : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("ecotraj_cli_dataset_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    // 2 x 2 pendulum grid at 20 Hz, 3 tasks per evaluation set.
    std::ofstream(dir_ / "tiny.json") << R"({
      "format": "ecotraj-dataset-config", "version": 1, "system": "pendulum", "robot": "pendulum",
      "sample_rate_hz": 20, "tf_s": {"range": [1.0, 1.0], "samples": 1}, "space": "joint",
      "start": [{"range": ["-pi/4", "pi/4"], "samples": 2}],
      "goal": [{"range": ["-pi/8", "pi/8"], "samples": 2}],
      "evaluation": {"inside": {"count": 3, "seed": 1},
                     "outside": {"count": 3, "seed": 2, "margin": 0.3}}})";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(CliDataset, GeneratesAndTrains) {
  const std::string out = (dir_ / "data").string();
  const Result r = RunCli({"dataset", "--robot", "pendulum", "--config",
                           (dir_ / "tiny.json").string(), "--out", out, "--threads", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("pendulum grid: 4 trajectories, 84 samples, 0 failed"), std::string::npos)
      << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir_ / "data" / "inside" / "samples.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "data" / "outside" / "meta.json"));
  const std::string model = (dir_ / "nn.json").string();
  const Result t = RunCli({"train", "--robot", "pendulum", "--data", out, "--model", "nn", "--out",
                           model, "--members", "2", "--hidden", "8,8", "--max-iterations", "30",
                           "--curves", (dir_ / "curves.csv").string()});
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("2 members, hidden 8 8"), std::string::npos) << t.out;
  EXPECT_TRUE(std::filesystem::exists(model));
  const Result g =
      RunCli({"train", "--robot", "pendulum", "--data", out, "--model", "gp", "--out",
              (dir_ / "gp.json").string(), "--inducing", "20", "--max-iterations", "10"});
  ASSERT_EQ(g.code, 0) << g.err;
  EXPECT_NE(g.out.find("one sparse GP per joint, 20 inducing points"), std::string::npos) << g.out;
  std::ifstream curves(dir_ / "curves.csv");
  std::string header, line;
  std::getline(curves, header);
  EXPECT_EQ(header, "member,iteration,train_loss,test_loss");
  int rows = 0;
  while (std::getline(curves, line)) ++rows;
  EXPECT_GE(rows, 2 * 2);  // both members, at least the initial point and one iteration
}

TEST_F(CliDataset, RefusesBadInput) {
  const std::string config = (dir_ / "tiny.json").string();
  const std::string out = (dir_ / "data").string();
  auto refused = [](const Result& r, int code, const std::string& needle) {
    EXPECT_EQ(r.code, code) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  };
  refused(RunCli({"dataset", "--robot", "pendulum", "--config", config, "--out", out, "--shard",
                  "3/2"}),
          1, "--shard '3/2'");
  refused(RunCli({"dataset", "--robot", "pendulum", "--config", config, "--out", out, "--sets",
                  "grid,all"}),
          1, "unknown set 'all'");
  refused(RunCli({"dataset", "--robot", "pendulum", "--config", (dir_ / "none.json").string(),
                  "--out", out}),
          1, "cannot open dataset config");
  refused(RunCli({"dataset", "--robot", "scara", "--config", config, "--out", out}), 1,
          "the scara has 2 joints");
  std::ofstream(dir_ / "file") << "x";
  refused(RunCli({"dataset", "--robot", "pendulum", "--config", config, "--out",
                  (dir_ / "file" / "sub").string(), "--sets", "grid"}),
          1, "cannot create output directory");
  refused(RunCli({"train", "--robot", "pendulum", "--data", (dir_ / "nothing").string(), "--model",
                  "nn", "--out", (dir_ / "m.json").string()}),
          1, "cannot open");
  refused(RunCli({"train", "--robot", "pendulum", "--data", out, "--model", "forest", "--out",
                  (dir_ / "m.json").string()}),
          1, "--model 'forest'");
}

}  // namespace
}  // namespace ecotraj::cli
