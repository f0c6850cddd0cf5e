// `ecotraj plan`: JSON keys and values (the best candidate is the argmin of the scores and the
// returned energy no higher, the saving consistent, the boundary conditions exact for residual
// models only), the trajectory CSV contract, the refine budget, a warning for a goal the long way
// round, and refusal of bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "tests/common/files.h"
#include "tests/common/json.h"
#include "tests/experiments/cli/plan_models.h"
#include "tests/experiments/cli/run_cli.h"
#include "tests/experiments/cli/trajectory_csv_contract.h"

namespace ecotraj::cli {
namespace {

using testing::RunCli;
using Result = testing::CliResult;

class CliPlan : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir("cli_plan");
    dir_ = new std::filesystem::path(tmp_->path());
    testing::TrainPendulumPlanModels(*dir_);
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete tmp_;
  }
  static test::TempDir* tmp_;
  static std::filesystem::path* dir_;
};
test::TempDir* CliPlan::tmp_ = nullptr;
std::filesystem::path* CliPlan::dir_ = nullptr;

// The planner's choice: "best" names the candidate of lowest energy score (or its polished
// version), candidate_energy_j is that score, unpolished_energy_j its score on the polish's rule,
// and the returned energy is no higher than that.
void ExpectBestIsTheArgmin(const nlohmann::json& j) {
  ASSERT_TRUE(j["candidates"].is_array());
  ASSERT_FALSE(j["candidates"].empty());
  const nlohmann::json* argmin = &j["candidates"][0];
  for (const nlohmann::json& c : j["candidates"]) {
    ASSERT_TRUE(test::HasKeys(c, {"name", "energy_j"}));
    EXPECT_GE(c["energy_j"].get<double>(), j["candidate_energy_j"].get<double>()) << c["name"];
    if (c["energy_j"].get<double>() < (*argmin)["energy_j"].get<double>()) argmin = &c;
  }
  const std::string best = j["best"], name = (*argmin)["name"];
  EXPECT_TRUE(best == name || best == "polished " + name) << best << " vs " << name;
  EXPECT_EQ(j["candidate_energy_j"].get<double>(), (*argmin)["energy_j"].get<double>());
  EXPECT_LE(j["energy_j"].get<double>(), j["unpolished_energy_j"].get<double>());
  if (best == name) {
    EXPECT_EQ(j["energy_j"].get<double>(), j["unpolished_energy_j"].get<double>());
  }
}

TEST_F(CliPlan, JsonHasTheDocumentedKeys) {
  const dynamics::Robot robot = dynamics::LoadRobot("pendulum");
  const ocp::Task task{Eigen::VectorXd::Constant(1, -0.5), Eigen::VectorXd::Constant(1, 0.6), 1.2};
  const Result s = RunCli(
      {"solve", "--robot", "pendulum", "--q0", "-0.5", "--qf", "0.6", "--tf", "1.2", "--json"});
  ASSERT_EQ(s.code, 0) << s.err;
  const double prior = test::ParseJson(s.out)["prior_energy_j"];
  for (const char* model : {"nn.json", "gp.json"}) {
    SCOPED_TRACE(model);
    const std::string csv = (*dir_ / "traj.csv").string();
    const Result r =
        RunCli({"plan", "--model", (*dir_ / model).string(), "--q0", "-0.5", "--qf", "0.6", "--tf",
                "1.2", "--samples", "4", "--json", "--out", csv, "--rate", "50"});
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = test::ParseJson(r.out);
    for (const char* key : {"energy_j", "prior_energy_j", "saving", "uncertainty", "plan_time_s",
                            "candidates", "boundary_error"}) {
      EXPECT_TRUE(j.contains(key)) << key;
    }
    EXPECT_TRUE(test::HasKeys(j, {"robot", "model", "target", "best", "candidate_energy_j"}));
    EXPECT_EQ(j["robot"], "pendulum");
    EXPECT_EQ(j["model"], std::string(model) == "nn.json" ? "nn-ensemble" : "svgp");
    EXPECT_EQ(j["target"], "residual");
    EXPECT_FALSE(j.contains("refine"));
    EXPECT_EQ(j["candidates"].size(), std::string(model) == "nn.json" ? 4u : 5u);
    EXPECT_LE(j["boundary_error"].get<double>(), 1e-12);
    EXPECT_NEAR(j["saving"].get<double>(),
                1.0 - j["energy_j"].get<double>() / j["prior_energy_j"].get<double>(), 1e-12);
    ExpectBestIsTheArgmin(j);
    // The same cubic prior as the oracle's, scored by the planner's quadrature.
    EXPECT_NEAR(j["prior_energy_j"].get<double>(), prior, 1e-8 * prior);
    EXPECT_GE(j["uncertainty"].get<double>(), 0.0);
    EXPECT_GT(j["plan_time_s"].get<double>(), 0.0);
    std::ifstream in(csv);
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header, "t,q_1,v_1,a_1,u_1,power_w");
    int rows = 0;
    for (std::string line; std::getline(in, line);) ++rows;
    EXPECT_EQ(rows, 61);  // 50 Hz over 1.2 s, both ends
    testing::ExpectTrajectoryCsv(csv, robot, task, 50.0);
  }
}

TEST_F(CliPlan, WithoutPolishTheBestCandidateIsReturned) {
  for (const char* model : {"nn.json", "gp.json"}) {
    SCOPED_TRACE(model);
    const Result r =
        RunCli({"plan", "--model", (*dir_ / model).string(), "--q0", "0.3", "--qf", "-0.4", "--tf",
                "1.4", "--samples", "6", "--polish-iterations", "0", "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = test::ParseJson(r.out);
    EXPECT_EQ(j["best"].get<std::string>().find("polished"), std::string::npos) << j["best"];
    EXPECT_EQ(j["candidates"].size(), std::string(model) == "nn.json" ? 4u : 7u);
    ExpectBestIsTheArgmin(j);
    EXPECT_EQ(j["energy_j"].get<double>(), j["candidate_energy_j"].get<double>());
  }
}

// float32 is the default; --float64 plans with double layers.
TEST_F(CliPlan, Float32NetworksPlanTheSameTaskToFloatRounding) {
  const std::vector<std::string> plan = {
      "plan", "--model", (*dir_ / "nn.json").string(), "--q0", "0.3", "--qf", "-0.4", "--tf",
      "1.4",  "--json"};
  std::vector<std::string> single = plan, twice = plan;
  single.push_back("--float32");
  twice.push_back("--float64");
  const Result d = RunCli(twice), f = RunCli(single), g = RunCli(plan);
  ASSERT_EQ(d.code, 0) << d.err;
  ASSERT_EQ(f.code, 0) << f.err;
  ASSERT_EQ(g.code, 0) << g.err;
  EXPECT_EQ(test::ParseJson(g.out)["energy_j"], test::ParseJson(f.out)["energy_j"])
      << "the default is single precision";
  const nlohmann::json jd = test::ParseJson(d.out), jf = test::ParseJson(f.out);
  EXPECT_EQ(jf["best"], jd["best"]);
  EXPECT_NE(jf["energy_j"].get<double>(), jd["energy_j"].get<double>())
      << "single-precision layers round differently";
  EXPECT_NEAR(jf["energy_j"].get<double>(), jd["energy_j"].get<double>(),
              1e-4 * std::abs(jd["energy_j"].get<double>()));
  // The boundary conditions hold exactly either way (the residual is scaled by s(xi) in double).
  EXPECT_LE(jf["boundary_error"].get<double>(), 1e-12) << jf["boundary_error"];
  ExpectBestIsTheArgmin(jf);
}

TEST_F(CliPlan, NaiveModelsMissTheBoundaryConditions) {
  const Result r = RunCli({"plan", "--model", (*dir_ / "naive-nn.json").string(), "--q0", "-0.5",
                           "--qf", "0.6", "--tf", "1.2", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = test::ParseJson(r.out);
  EXPECT_EQ(j["target"], "naive");
  EXPECT_EQ(j["candidates"].size(), 3u);  // the mean and 2 members
  EXPECT_GT(j["boundary_error"].get<double>(), 1e-6);
  ExpectBestIsTheArgmin(j);
}

// From the best candidate (the default polish already lands within the refine's tolerance here).
TEST_F(CliPlan, RefineReachesTheOracle) {
  const Result r =
      RunCli({"plan", "--model", (*dir_ / "nn.json").string(), "--q0", "-0.5", "--qf", "0.6",
              "--tf", "1.2", "--polish-iterations", "0", "--refine", "50it", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const Result s = RunCli(
      {"solve", "--robot", "pendulum", "--q0", "-0.5", "--qf", "0.6", "--tf", "1.2", "--json"});
  ASSERT_EQ(s.code, 0) << s.err;
  const nlohmann::json j = test::ParseJson(r.out), o = test::ParseJson(s.out);
  EXPECT_NEAR(j["energy_j"].get<double>(), o["energy_j"].get<double>(),
              1e-6 * std::abs(o["energy_j"].get<double>()));
  EXPECT_TRUE(j["refine"]["used"].get<bool>());
  const nlohmann::json& refine = j["refine"];
  ASSERT_TRUE(test::HasKeys(refine, {"budget", "status", "iterations", "solve_time_s",
                                     "candidate_energy_j", "refined_energy_j", "used"}));
  EXPECT_EQ(refine["budget"], "50it");
  EXPECT_LE(refine["iterations"].get<int>(), 50);
  // Used because it is better; then it is what is returned, and the prior is the oracle's.
  EXPECT_LT(refine["refined_energy_j"].get<double>(), refine["candidate_energy_j"].get<double>());
  EXPECT_EQ(j["energy_j"].get<double>(), refine["refined_energy_j"].get<double>());
  EXPECT_EQ(j["prior_energy_j"].get<double>(), o["prior_energy_j"].get<double>());
  EXPECT_NEAR(j["saving"].get<double>(),
              1.0 - j["energy_j"].get<double>() / j["prior_energy_j"].get<double>(), 1e-12);
}

// A pendulum swing in 0.22 s: the learned trajectory needs more than the 100 N m limit, so the
// plan is "limits_violated" with exit status 3; the constrained refine repairs it.
TEST_F(CliPlan, AViolatingPlanIsExitStatus3UnlessRefineRepairsIt) {
  const std::vector<std::string> task = {"plan",      "--model", (*dir_ / "nn.json").string(),
                                         "--q0=-0.5", "--qf",    "0.6",
                                         "--tf",      "0.22",    "--json"};
  const Result r = RunCli(task);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("exceeds the robot's limits"), std::string::npos) << r.err;
  const nlohmann::json j = test::ParseJson(r.out);
  EXPECT_EQ(j["status"], "limits_violated");
  EXPECT_FALSE(j["limits"]["feasible"].get<bool>());
  EXPECT_GT(j["limits"]["max_torque_ratio"].get<double>(), 1.001);

  std::vector<std::string> refine = task;
  refine.insert(refine.end(), {"--refine", "100it"});
  const Result fixed = RunCli(refine);
  EXPECT_EQ(fixed.code, 0) << fixed.err;
  const nlohmann::json f = test::ParseJson(fixed.out);
  EXPECT_EQ(f["status"], "ok");
  EXPECT_TRUE(f["limits"]["feasible"].get<bool>());
  EXPECT_TRUE(f["refine"]["used"].get<bool>());
  EXPECT_TRUE(f["refine"]["limits"]["feasible"].get<bool>());
  EXPECT_LE(f["limits"]["max_torque_ratio"].get<double>(), 1.001);

  std::vector<std::string> off = task;
  off.insert(off.end(), {"--limits", "off"});
  const Result unchecked = RunCli(off);
  EXPECT_EQ(unchecked.code, 0) << unchecked.err;
  EXPECT_FALSE(test::ParseJson(unchecked.out).contains("limits"));
}

// A goal the long way round (the pendulum's joint is continuous: 2.5 - 2 pi is 1.78 rad from
// -2, not 4.5) is planned as given, with one line on stderr naming the joint.
TEST_F(CliPlan, LongWayRoundIsPlannedAsGivenWithAWarning) {
  const Result r = RunCli({"plan", "--model", (*dir_ / "nn.json").string(), "--q0", "-2", "--qf",
                           "2.5", "--tf", "1.2", "--samples", "4", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err,
            "warning: joint (qf[0] = 2.5 -> -3.78319) could reach its goal the short way within "
            "its limits; the task is solved as given\n");
  EXPECT_LE(test::ParseJson(r.out)["boundary_error"].get<double>(), 1e-12);
}

TEST_F(CliPlan, BadInputIsRefusedWithAMessage) {
  const std::string nn = (*dir_ / "nn.json").string();
  testing::ExpectEachRefused(
      {"plan", "--model", nn},
      {
          {{"--q0", "nan", "--qf", "0.6", "--tf", "1"}, "--q0"},
          {{"--q0", "0.1", "--qf", "0.6", "--tf", "0"}, "tf = 0"},
          {{"--q0", "0.1,0.2", "--qf", "0.6", "--tf", "1"}, "q0 has 2 entries"},
          {{"--q0", "0.1", "--qf", "0.6", "--tf", "1", "--robot", "scara"},
           "trained for the pendulum"},
          {{"--q0", "0.1", "--qf", "0.6", "--tf", "1", "--refine", "fast"}, "--refine 'fast'"},
          {{"--q0", "0.1", "--qf", "0.6", "--tf", "1", "--refine=99999999999it"},
           "--refine '99999999999it': at most 100000 iterations (it) are accepted"},
          {{"--q0", "0.1", "--qf", "0.6", "--tf", "1", "--refine", "5000s"},
           "--refine '5000s': at most 3600 s of solver time"},
          // The output's samples are bounded as solve's --out rows, before planning.
          {{"--q0", "0.1", "--qf", "0.6", "--tf", "2", "--rate", "1e6"},
           "--rate = 1000000 Hz over 2 s gives more than 1000000 rows"},
          {{"--q0", "0.1", "--qf", "0.6", "--tf", "1", "--rate", "0"},
           "--rate must be a finite rate > 0"},
      });
  // A truncated model file.
  const std::string text = test::ReadBytes(nn);
  const std::string cut = (*dir_ / "cut.json").string();
  test::WriteBytes(cut, text.substr(0, text.size() / 2));
  EXPECT_TRUE(testing::Refused(
      RunCli({"plan", "--model", cut, "--q0", "0", "--qf", "0.5", "--tf", "1"}), 1, "cut.json"));
}

// The model records its training data's robot files: the same pendulum with 10x masses is
// planned for with a warning, and --json says the robot does not match.
TEST_F(CliPlan, ARobotOtherThanTheModelsIsPlannedForWithAWarning) {
  const std::string nn = (*dir_ / "nn.json").string();
  const std::vector<std::string> task = {"--q0=-0.5", "--qf", "0.6", "--tf", "1.2", "--json"};
  std::vector<std::string> args = {"plan", "--model", nn};
  args.insert(args.end(), task.begin(), task.end());
  const Result same = RunCli(args);
  ASSERT_EQ(same.code, 0) << same.err;
  EXPECT_EQ(same.err, "");
  EXPECT_EQ(test::ParseJson(same.out)["robot_matches_model"], true);

  const dynamics::Robot pendulum = dynamics::LoadRobot("pendulum");
  std::string urdf = test::ReadBytes(pendulum.urdf_path);
  const size_t at = urdf.find("<mass value=\"");
  ASSERT_NE(at, std::string::npos);
  size_t used = 0;
  const double mass = std::stod(urdf.substr(at + 13), &used);
  urdf.replace(at + 13, used, std::to_string(10 * mass));
  const std::filesystem::path heavy = *dir_ / "heavy";
  std::filesystem::create_directories(heavy);
  test::WriteBytes(heavy / "pendulum.urdf", urdf);
  test::WriteBytes(heavy / "pendulum.actuators.json", test::ReadBytes(pendulum.actuator_path));
  args.insert(args.end(), {"--robot", (heavy / "pendulum.urdf").string()});
  const Result other = RunCli(args);
  ASSERT_EQ(other.code, 0) << other.err;
  EXPECT_NE(other.err.find("warning: the robot pendulum is not the one the model was trained "
                           "for: its URDF '" +
                           (heavy / "pendulum.urdf").string() + "' differs"),
            std::string::npos)
      << other.err;
  const nlohmann::json j = test::ParseJson(other.out);
  EXPECT_EQ(j["robot_matches_model"], false);
  EXPECT_EQ(j["robot"], "pendulum");
}

}  // namespace
}  // namespace ecotraj::cli
