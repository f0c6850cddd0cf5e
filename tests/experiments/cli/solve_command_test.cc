// `ecotraj solve`: the JSON values (energy below the prior, the saving and the energy parts
// consistent, the work-energy balance of the mechanical part, the verification by simulation
// close), the trajectory CSV (its contract, and its power integrating to the energy), exit
// status 3 when the solve stops early, a warning for a goal the long way round, and refusal of
// bad input with exit status 1; the same for `--solver ipopt` (the IPOPT peer, skipped in a build
// without IPOPT, where it must be refused).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/ipopt/ipopt_oracle.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "tests/common/files.h"
#include "tests/common/json.h"
#include "tests/experiments/cli/run_cli.h"
#include "tests/experiments/cli/trajectory_csv_contract.h"

namespace ecotraj::cli {
namespace {

using testing::RunCli;
using Result = testing::CliResult;

constexpr double kGravityTorque = 14.7;  // the pendulum's m g l, N m: tau = 14.7 sin q + ...

ocp::Task MakeTask(std::vector<double> q0, std::vector<double> qf, double tf) {
  return {Eigen::Map<Eigen::VectorXd>(q0.data(), q0.size()),
          Eigen::Map<Eigen::VectorXd>(qf.data(), qf.size()), tf};
}

// Full precision, so the command solves exactly `task`.
std::string Text(double x) {
  std::ostringstream os;
  os.precision(17);
  os << x;
  return os.str();
}
std::string Text(const Eigen::VectorXd& x) {
  std::string s;
  for (Eigen::Index i = 0; i < x.size(); ++i) s += (i ? "," : "") + Text(x(i));
  return s;
}

nlohmann::json SolveJson(const std::string& robot, const ocp::Task& task,
                         std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"solve", "--robot",     robot,  "--q0",        Text(task.q0),
                                   "--qf",  Text(task.qf), "--tf", Text(task.tf), "--json"};
  args.insert(args.end(), extra.begin(), extra.end());
  const Result r = RunCli(args);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  return test::ParseJson(r.out);
}

void ExpectOptimumVerified(const nlohmann::json& j) {
  ASSERT_TRUE(test::HasKeys(
      j, {"robot", "energy_j", "prior_energy_j", "saving", "converged", "status", "message",
          "iterations", "solve_time_s", "energy_parts_j", "resolution", "verification"}));
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_EQ(j["status"], "converged");
  EXPECT_GE(j["iterations"].get<int>(), 1);
  EXPECT_GT(j["solve_time_s"].get<double>(), 0.0);
  const double energy = j["energy_j"], prior = j["prior_energy_j"];
  EXPECT_LT(energy, prior) << "the optimum is not below the cubic prior";
  EXPECT_NEAR(j["saving"].get<double>(), (prior - energy) / prior, 1e-12);
  const nlohmann::json& parts = j["energy_parts_j"];
  ASSERT_TRUE(test::HasKeys(parts, {"joule", "mechanical", "friction"}));
  EXPECT_NEAR(parts["joule"].get<double>() + parts["mechanical"].get<double>(), energy,
              1e-12 * std::abs(energy));
  EXPECT_GT(parts["joule"].get<double>(), 0.0);
  EXPECT_GE(parts["friction"].get<double>(), 0.0) << "friction does not dissipate";
  const nlohmann::json& ver = j["verification"];
  ASSERT_TRUE(test::HasKeys(ver, {"integrated", "terminal_position_error",
                                  "terminal_velocity_error", "max_deviation", "energy_j"}));
  EXPECT_TRUE(ver["integrated"].get<bool>());
  EXPECT_FALSE(ver.contains("message"));
  EXPECT_LE(ver["terminal_position_error"].get<double>(), 1e-6);
  EXPECT_LE(ver["terminal_velocity_error"].get<double>(), 1e-6);
  EXPECT_LE(ver["max_deviation"].get<double>(), 1e-6);
  EXPECT_GE(ver["max_deviation"].get<double>(), ver["terminal_position_error"].get<double>());
  EXPECT_NEAR(ver["energy_j"].get<double>(), energy, 1e-6 * std::abs(energy));
}

TEST(SolveCommand, PendulumOptimumIsVerifiedAndBalancesItsEnergy) {
  const ocp::Task task = MakeTask({-0.5}, {0.6}, 1.2);
  const nlohmann::json j = SolveJson("pendulum", task, {"--segments", "10", "--degree", "4"});
  ExpectOptimumVerified(j);
  EXPECT_EQ(j["robot"], "pendulum");
  EXPECT_EQ(j["resolution"]["segments"], 10);
  EXPECT_EQ(j["resolution"]["degree"], 4);
  // At rest at both ends: the mechanical work is the friction loss plus the potential energy
  // gained, m g l (cos q0 - cos qf).
  const nlohmann::json& parts = j["energy_parts_j"];
  EXPECT_NEAR(parts["mechanical"].get<double>() - parts["friction"].get<double>(),
              kGravityTorque * (std::cos(task.q0(0)) - std::cos(task.qf(0))), 1e-8);
}

TEST(SolveCommand, ScaraOptimumIsVerifiedAndDoesNoNetMechanicalWorkButFriction) {
  const ocp::Task task = MakeTask({0.0, 0.3}, {1.0, -0.5}, 1.5);
  const nlohmann::json j = SolveJson("scara", task);
  ExpectOptimumVerified(j);
  // Horizontal arm at rest at both ends: all the mechanical work goes into friction.
  const nlohmann::json& parts = j["energy_parts_j"];
  EXPECT_NEAR(parts["mechanical"].get<double>(), parts["friction"].get<double>(),
              1e-8 * std::abs(parts["friction"].get<double>()));
  // The defaults are echoed.
  const ocp::OracleOptions defaults;
  EXPECT_EQ(j["resolution"]["segments"], defaults.segments);
  EXPECT_EQ(j["resolution"]["degree"], defaults.degree);
  EXPECT_EQ(j["resolution"]["knot_grading"], defaults.knot_grading);
}

TEST(SolveCommand, CsvFollowsItsContract) {
  const test::TempDir dir("cli_solve");
  const dynamics::Robot scara = dynamics::LoadRobot("scara");
  // tf * rate: 300 (an integer) and 307.5 (the last step is shorter).
  for (const double tf : {1.5, 1.5375}) {
    SCOPED_TRACE("tf " + Text(tf));
    const ocp::Task task = MakeTask({0.0, 0.3}, {1.0, -0.5}, tf);
    SolveJson("scara", task, {"--out", dir / "traj.csv", "--rate", "200"});
    testing::ExpectTrajectoryCsv(dir / "traj.csv", scara, task, 200.0);
  }
  // The default rate is 100 Hz.
  const ocp::Task task = MakeTask({0.0, 0.3}, {1.0, -0.5}, 1.5);
  SolveJson("scara", task, {"--out", dir / "default.csv"});
  testing::ExpectTrajectoryCsv(dir / "default.csv", scara, task, 100.0);
}

TEST(SolveCommand, CsvPowerIntegratesToTheEnergy) {
  const test::TempDir dir("cli_solve");
  const ocp::Task task = MakeTask({-0.5}, {0.6}, 1.5);
  const nlohmann::json j =
      SolveJson("pendulum", task, {"--out", dir / "traj.csv", "--rate", "200"});
  const test::NumericTable csv =
      testing::ExpectTrajectoryCsv(dir / "traj.csv", dynamics::LoadRobot("pendulum"), task, 200.0);
  // Simpson's rule over the 300 uniform steps.
  ASSERT_EQ(csv.rows.size(), 301u);
  const std::size_t m = csv.rows.size() - 1;
  double integral = 0;
  for (std::size_t k = 0; k <= m; ++k) {
    integral += (k == 0 || k == m ? 1 : (k % 2 ? 4 : 2)) * csv.rows[k].back();
  }
  integral *= task.tf / m / 3;
  const double energy = j["energy_j"];
  EXPECT_NEAR(integral, energy, 1e-6 * energy);
}

// A joint task is solved as given; a goal the long way round is warned about in one line naming
// the joints that could take the short way within their limits (SCARA joint1: +-2 pi; joint2:
// +-3, so 2.5 -> -2.5 has no short way inside).
TEST(SolveCommand, LongWayRoundIsSolvedAsGivenWithAWarning) {
  const Result r = RunCli(
      {"solve", "--robot", "scara", "--q0", "-2,2.5", "--qf", "2.5,-2.5", "--tf", "3", "--json"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err,
            "warning: joint1 (qf[0] = 2.5 -> -3.78319) could reach its goal the short way within "
            "its limits; the task is solved as given\n");
  const nlohmann::json j = test::ParseJson(r.out);
  EXPECT_TRUE(j["converged"].get<bool>());
}

TEST(SolveCommand, StoppingEarlyIsExitStatus3WithTheResult) {
  const Result r = RunCli({"solve", "--robot", "scara", "--q0", "0,0.3", "--qf", "1,-0.5", "--tf",
                           "1.5", "--max-iterations", "1", "--json"});
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("not an optimum (no_convergence)"), std::string::npos) << r.err;
  const nlohmann::json j = test::ParseJson(r.out);
  EXPECT_FALSE(j["converged"].get<bool>());
  EXPECT_EQ(j["status"], "no_convergence");
  EXPECT_EQ(j["iterations"], 1);
  EXPECT_NEAR(j["saving"].get<double>(),
              1.0 - j["energy_j"].get<double>() / j["prior_energy_j"].get<double>(), 1e-12);
  const Result text = RunCli({"solve", "--robot", "scara", "--q0", "0,0.3", "--qf", "1,-0.5",
                              "--tf", "1.5", "--max-iterations", "1"});
  EXPECT_EQ(text.code, 3);
  EXPECT_NE(text.out.find("NOT an optimum"), std::string::npos) << text.out;
}

// Joint limits: the SCARA's elbow turning 5.6 rad in 0.5 s needs an average 11.2 rad/s, beyond
// its 10 rad/s: "infeasible", exit 3, with the smallest violation reached; --limits off solves
// the unconstrained OCP (no "limits").
TEST(SolveCommand, AnInfeasibleTaskIsExitStatus3WithItsViolation) {
  const std::vector<std::string> task = {"--q0", "0,-2.8", "--qf",  "0,2.8",
                                         "--tf", "0.5",    "--json"};
  std::vector<std::string> args = {"solve", "--robot", "scara"};
  args.insert(args.end(), task.begin(), task.end());
  const Result r = RunCli(args);
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("not an optimum (infeasible)"), std::string::npos) << r.err;
  const nlohmann::json j = test::ParseJson(r.out);
  EXPECT_EQ(j["status"], "infeasible");
  EXPECT_FALSE(j["converged"].get<bool>());
  EXPECT_NE(j["message"].get<std::string>().find("smallest violation"), std::string::npos);
  ASSERT_TRUE(
      test::HasKeys(j["limits"], {"feasible", "max_torque_ratio", "max_velocity_ratio",
                                  "max_position_violation_rad", "active", "samples", "screened"}));
  EXPECT_FALSE(j["limits"]["feasible"].get<bool>());
  EXPECT_FALSE(j["limits"]["screened"].get<bool>());  // a violated limit is the dense pass's
  EXPECT_GE(j["limits"]["samples"].get<int>(), 1000);
  EXPECT_GT(j["limits"]["max_velocity_ratio"].get<double>(), 1.001);
  bool velocity_violated = false;
  for (const nlohmann::json& a : j["limits"]["active"]) {
    ASSERT_TRUE(test::HasKeys(a, {"joint", "kind", "peak", "violated"}));
    velocity_violated |= a["kind"] == "velocity" && a["violated"].get<bool>();
  }
  EXPECT_TRUE(velocity_violated);

  args.push_back("--limits");
  args.push_back("off");
  const Result off = RunCli(args);
  EXPECT_EQ(off.code, 0) << off.err;
  const nlohmann::json o = test::ParseJson(off.out);
  EXPECT_EQ(o["status"], "converged");
  EXPECT_FALSE(o.contains("limits"));
}

// A pendulum swing in 0.23 s needs more than its 100 N m unconstrained; with the limit held the
// solve converges on it, with the energy above the unconstrained optimum's.
TEST(SolveCommand, AnActiveTorqueLimitIsHeld) {
  const ocp::Task task = MakeTask({-0.5}, {0.6}, 0.23);
  const nlohmann::json on = SolveJson("pendulum", task);
  const nlohmann::json off = SolveJson("pendulum", task, {"--limits", "off"});
  EXPECT_EQ(on["status"], "converged");
  EXPECT_TRUE(on["limits"]["feasible"].get<bool>());
  EXPECT_LE(on["limits"]["max_torque_ratio"].get<double>(), 1.001);
  EXPECT_GE(on["limits"]["max_torque_ratio"].get<double>(), 0.999);
  ASSERT_FALSE(on["limits"]["active"].empty());
  EXPECT_EQ(on["limits"]["active"][0]["kind"], "torque");
  EXPECT_GT(on["energy_j"].get<double>(), off["energy_j"].get<double>());
  EXPECT_TRUE(testing::Refused(RunCli({"solve", "--robot", "pendulum", "--q0=-0.5", "--qf", "0.6",
                                       "--tf", "1", "--limits", "maybe"}),
                               2, "--limits"));
}

TEST(SolveCommand, RefusesBadInput) {
  const test::TempDir dir("cli_solve");
  testing::ExpectEachRefused(
      {"solve", "--robot", "scara", "--out", dir / "no.csv"},
      {
          {{"--q0", "0", "--qf", "1,2", "--tf", "1"}, "q0 has 1 entry, the scara has 2 joints"},
          {{"--q0", "0,nan", "--qf", "1,2", "--tf", "1"}, "--q0 entry 2 ('nan') is not finite"},
          {{"--q0", "0,0", "--qf", "1,2", "--tf", "-1"}, "tf = -1 must be a finite duration > 0 s"},
          {{"--q0", "0,0", "--qf", "1,9", "--tf", "1"}, "qf[1] = 9 is above the upper limit 3"},
          {{"--q0", "0,0", "--qf", "1,2", "--tf", "1", "--rate", "0"},
           "--rate must be a finite rate > 0"},
          {{"--q0", "0,0", "--qf", "1,2", "--tf", "1", "--segments", "0"},
           "segments = 0 must be in [1, 1000]"},
          {{"--q0", "0,0", "--qf", "1,2", "--tf", "1", "--knot-grading", "1"},
           "knot_grading must be in [0, 1)"},
          {{"--q0", "0,0", "--qf", "1,2", "--tf", "1", "--degree", "9"}, "degree must be in"},
      });
  EXPECT_FALSE(std::filesystem::exists(dir / "no.csv"));
  EXPECT_TRUE(testing::Refused(RunCli({"solve", "--robot", "scara", "--q0", "0,0", "--tf", "1"}), 2,
                               "--qf is required"));
}

// ---------------------------------------------------------------------------------------------
// --solver ipopt: the IPOPT peer of the oracle (ocp/ipopt/ipopt_oracle.h).

#define SKIP_WITHOUT_IPOPT() \
  if (!ocp::IpoptAvailable()) GTEST_SKIP() << "built without IPOPT (ECOTRAJ_IPOPT off)"

std::vector<std::string> Ipopt(std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"--solver", "ipopt"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

TEST(SolveCommand, IpoptOptimumIsVerifiedAndNamesItsSolverAndResolution) {
  SKIP_WITHOUT_IPOPT();
  const ocp::Task task = MakeTask({0.0, 0.3}, {1.0, -0.5}, 1.5);
  const nlohmann::json j = SolveJson("scara", task, Ipopt({"--ipopt-intervals", "60"}));
  ExpectOptimumVerified(j);
  EXPECT_EQ(j["solver"], "ipopt");
  ASSERT_TRUE(test::HasKeys(j["resolution"], {"intervals", "grading", "hessian", "ipopt"}));
  EXPECT_EQ(j["resolution"]["intervals"], 60);
  EXPECT_EQ(j["resolution"]["hessian"], "exact");
  EXPECT_EQ(j["resolution"]["ipopt"], ocp::IpoptVersion());
  EXPECT_FALSE(j["resolution"].contains("segments"));
  // Horizontal arm at rest at both ends: all the mechanical work goes into friction.
  const nlohmann::json& parts = j["energy_parts_j"];
  EXPECT_NEAR(parts["mechanical"].get<double>(), parts["friction"].get<double>(),
              1e-8 * std::abs(parts["friction"].get<double>()));
  // The defaults are echoed; the limited-memory Hessian is named.
  const nlohmann::json d = SolveJson("pendulum", MakeTask({-0.5}, {0.6}, 1.2), Ipopt());
  EXPECT_EQ(d["solver"], "ipopt");
  EXPECT_EQ(d["resolution"]["intervals"], ocp::IpoptOptions{}.intervals);
  EXPECT_EQ(d["resolution"]["grading"], ocp::IpoptOptions{}.grading);
  const nlohmann::json l = SolveJson("pendulum", MakeTask({-0.5}, {0.6}, 1.2),
                                     Ipopt({"--ipopt-hessian", "limited-memory"}));
  EXPECT_EQ(l["resolution"]["hessian"], "limited-memory");
  EXPECT_EQ(l["status"], "converged");
  // The oracle says which solver it is too.
  EXPECT_EQ(SolveJson("pendulum", MakeTask({-0.5}, {0.6}, 1.2))["solver"], "ceres");
}

// The two solvers agree on a small SCARA task within the 0.1 % the cross-check holds them to
// (ocp/README.md), with their default settings.
TEST(SolveCommand, IpoptAgreesWithCeres) {
  SKIP_WITHOUT_IPOPT();
  const ocp::Task task = MakeTask({0.2, -0.4}, {1.1, 0.5}, 1.2);
  const nlohmann::json ceres = SolveJson("scara", task, {"--solver", "ceres"});
  const nlohmann::json ipopt = SolveJson("scara", task, Ipopt());
  ASSERT_EQ(ceres["status"], "converged");
  ASSERT_EQ(ipopt["status"], "converged");
  const double e_ceres = ceres["energy_j"], e_ipopt = ipopt["energy_j"];
  EXPECT_NEAR(e_ipopt, e_ceres, 1e-3 * std::abs(e_ceres));
  EXPECT_GT(ipopt["prior_energy_j"].get<double>(), e_ipopt);
}

TEST(SolveCommand, IpoptCsvFollowsItsContract) {
  SKIP_WITHOUT_IPOPT();
  const test::TempDir dir("cli_solve_ipopt");
  const dynamics::Robot scara = dynamics::LoadRobot("scara");
  const ocp::Task task = MakeTask({0.0, 0.3}, {1.0, -0.5}, 1.5375);
  SolveJson("scara", task, Ipopt({"--out", dir / "traj.csv", "--rate", "200"}));
  testing::ExpectTrajectoryCsv(dir / "traj.csv", scara, task, 200.0);
  // Text output names the solver and the file.
  const Result text = RunCli({"solve", "--robot", "scara", "--q0", "0,0.3", "--qf", "1,-0.5",
                              "--tf", "1.5", "--solver", "ipopt", "--out", dir / "text.csv"});
  EXPECT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("scara (IPOPT): converged"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("trajectory written to"), std::string::npos) << text.out;
  testing::ExpectTrajectoryCsv(dir / "text.csv", scara, MakeTask({0.0, 0.3}, {1.0, -0.5}, 1.5),
                               100.0);
}

TEST(SolveCommand, IpoptStoppingEarlyIsExitStatus3WithTheResult) {
  SKIP_WITHOUT_IPOPT();
  const Result r = RunCli({"solve", "--robot", "scara", "--q0", "0,0.3", "--qf", "1,-0.5", "--tf",
                           "1.5", "--solver", "ipopt", "--max-iterations", "1", "--json"});
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("not an optimum (no_convergence)"), std::string::npos) << r.err;
  const nlohmann::json j = test::ParseJson(r.out);
  EXPECT_FALSE(j["converged"].get<bool>());
  EXPECT_EQ(j["status"], "no_convergence");
  EXPECT_EQ(j["iterations"], 1);
  EXPECT_NE(j["message"].get<std::string>().find("Maximum_Iterations_Exceeded"), std::string::npos);
  // Infeasible (the SCARA's elbow 5.6 rad in 0.5 s, above its 10 rad/s) is exit status 3 as well.
  const Result inf = RunCli({"solve", "--robot", "scara", "--q0", "0,-2.8", "--qf", "0,2.8", "--tf",
                             "0.5", "--solver", "ipopt", "--ipopt-intervals", "20", "--json"});
  EXPECT_EQ(inf.code, 3);
  const nlohmann::json ji = test::ParseJson(inf.out);
  EXPECT_FALSE(ji["converged"].get<bool>());
  EXPECT_NE(ji["status"], "converged");
}

TEST(SolveCommand, IpoptRefusesBadInput) {
  SKIP_WITHOUT_IPOPT();
  const test::TempDir dir("cli_solve_ipopt");
  testing::ExpectEachRefused(
      {"solve", "--robot", "scara", "--q0", "0,0", "--qf", "1,2", "--tf", "1", "--solver", "ipopt",
       "--out", dir / "no.csv"},
      {
          {{"--ipopt-intervals", "0"}, "intervals = 0 must be in [2, 1000]"},
          {{"--ipopt-intervals", "1001"}, "intervals = 1001 must be in [2, 1000]"},
          {{"--ipopt-intervals", "1"}, "intervals = 1 must be in [2, 1000]"},
          {{"--rate", "0"}, "--rate must be a finite rate > 0"},
      });
  EXPECT_FALSE(std::filesystem::exists(dir / "no.csv"));
  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"--solver", "nope"},
        std::vector<std::string>{"--solver", "ipopt", "--ipopt-hessian", "bfgs"},
        std::vector<std::string>{"--solver", "ipopt", "--ipopt-intervals", "many"}}) {
    std::vector<std::string> args = {"solve", "--robot", "scara", "--q0", "0,0",
                                     "--qf",  "1,2",     "--tf",  "1"};
    args.insert(args.end(), bad.begin(), bad.end());
    EXPECT_TRUE(testing::Refused(RunCli(args), 2, bad[bad.size() - 2])) << bad.back();
  }
}

// A build without IPOPT refuses --solver ipopt, saying why.
TEST(SolveCommand, IpoptIsRefusedWithoutIpopt) {
  if (ocp::IpoptAvailable()) GTEST_SKIP() << "built with IPOPT " << ocp::IpoptVersion();
  EXPECT_TRUE(testing::Refused(RunCli({"solve", "--robot", "scara", "--q0", "0,0", "--qf", "1,2",
                                       "--tf", "1", "--solver", "ipopt"}),
                               1, "built without IPOPT"));
}

}  // namespace
}  // namespace ecotraj::cli
