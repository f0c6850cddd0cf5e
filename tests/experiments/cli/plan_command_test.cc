// `ecotraj plan`: JSON keys, CSV output, the refine budget, and refusal of bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli {
namespace {

using testing::RunCli;
using Result = testing::CliResult;

class CliPlan : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                     ("ecotraj_cli_plan_" + std::to_string(::getpid())));
    std::filesystem::create_directories(*dir_);
    std::ofstream(*dir_ / "tiny.json") << R"({
      "format": "ecotraj-dataset-config", "version": 1, "system": "pendulum", "robot": "pendulum",
      "sample_rate_hz": 20, "tf_s": {"range": [1.0, 1.5], "samples": 2}, "space": "joint",
      "start": [{"range": ["-pi/4", "pi/4"], "samples": 3}],
      "goal": [{"range": ["-pi/4", "pi/4"], "samples": 3}],
      "requirements": [{"type": "not_equal", "index": 0}],
      "evaluation": {"inside": {"count": 1, "seed": 1},
                     "outside": {"count": 1, "seed": 2, "margin": 0.3}}})";
    const std::string data = (*dir_ / "data").string();
    ASSERT_EQ(RunCli({"dataset", "--robot", "pendulum", "--config", (*dir_ / "tiny.json").string(),
                      "--out", data, "--sets", "grid"})
                  .code,
              0);
    ASSERT_EQ(RunCli({"train", "--robot", "pendulum", "--data", data, "--model", "nn", "--out",
                      (*dir_ / "nn.json").string(), "--members", "3", "--hidden", "8,8",
                      "--max-iterations", "60"})
                  .code,
              0);
    ASSERT_EQ(RunCli({"train", "--robot", "pendulum", "--data", data, "--model", "gp", "--out",
                      (*dir_ / "gp.json").string(), "--inducing", "20"})
                  .code,
              0);
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  static std::filesystem::path* dir_;
};
std::filesystem::path* CliPlan::dir_ = nullptr;

TEST_F(CliPlan, JsonHasTheDocumentedKeys) {
  for (const char* model : {"nn.json", "gp.json"}) {
    const std::string csv = (*dir_ / "traj.csv").string();
    const Result r =
        RunCli({"plan", "--model", (*dir_ / model).string(), "--q0", "-0.5", "--qf", "0.6", "--tf",
                "1.2", "--samples", "4", "--json", "--out", csv, "--rate", "50"});
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    for (const char* key : {"energy_j", "prior_energy_j", "saving", "uncertainty", "plan_time_s",
                            "candidates", "boundary_error"}) {
      EXPECT_TRUE(j.contains(key)) << key;
    }
    EXPECT_EQ(j["candidates"].size(), std::string(model) == "nn.json" ? 4u : 5u);
    EXPECT_LE(j["boundary_error"].get<double>(), 1e-12);
    EXPECT_NEAR(j["saving"].get<double>(),
                1.0 - j["energy_j"].get<double>() / j["prior_energy_j"].get<double>(), 1e-12);
    std::ifstream in(csv);
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header, "t,q_1,v_1,a_1,u_1,power_w");
    int rows = 0;
    for (std::string line; std::getline(in, line);) ++rows;
    EXPECT_EQ(rows, 61);  // 50 Hz over 1.2 s, both ends
  }
}

TEST_F(CliPlan, RefineReachesTheOracle) {
  const Result r = RunCli({"plan", "--model", (*dir_ / "nn.json").string(), "--q0", "-0.5", "--qf",
                           "0.6", "--tf", "1.2", "--refine", "50it", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const Result s = RunCli(
      {"solve", "--robot", "pendulum", "--q0", "-0.5", "--qf", "0.6", "--tf", "1.2", "--json"});
  ASSERT_EQ(s.code, 0) << s.err;
  const nlohmann::json j = nlohmann::json::parse(r.out), o = nlohmann::json::parse(s.out);
  EXPECT_NEAR(j["energy_j"].get<double>(), o["energy_j"].get<double>(),
              1e-6 * std::abs(o["energy_j"].get<double>()));
  EXPECT_TRUE(j["refine"]["used"].get<bool>());
}

TEST_F(CliPlan, BadInputIsRefusedWithAMessage) {
  const std::string nn = (*dir_ / "nn.json").string();
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--q0", "nan", "--qf", "0.6", "--tf", "1"}, "--q0"},
      {{"--q0", "0.1", "--qf", "0.6", "--tf", "0"}, "tf = 0"},
      {{"--q0", "0.1,0.2", "--qf", "0.6", "--tf", "1"}, "q0 has 2 entries"},
      {{"--q0", "0.1", "--qf", "0.6", "--tf", "1", "--robot", "scara"}, "trained for the pendulum"},
      {{"--q0", "0.1", "--qf", "0.6", "--tf", "1", "--refine", "fast"}, "--refine 'fast'"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"plan", "--model", nn};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const Result r = RunCli(args);
    EXPECT_EQ(r.code, 1) << c.message;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
  // A truncated model file.
  std::string text;
  {
    std::ifstream in(nn);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  const std::string cut = (*dir_ / "cut.json").string();
  std::ofstream(cut) << text.substr(0, text.size() / 2);
  const Result r = RunCli({"plan", "--model", cut, "--q0", "0", "--qf", "0.5", "--tf", "1"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cut.json"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace ecotraj::cli
