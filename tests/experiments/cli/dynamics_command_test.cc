// `ecotraj dynamics`: JSON keys and values, and refusal of bad input with exit status 1.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli {
namespace {

using testing::RunCli;
using Result = testing::CliResult;

TEST(DynamicsCommand, JsonMatchesLibrary) {
  const Result r = RunCli({"dynamics", "--robot", "ur5e", "--q", "0.1,-1.2,1.3,-0.4,0.5,0.6", "--v",
                           "0.3,-0.2,0.1,0.4,-0.5,0.6", "--a", "1,-2,3,-4,5,-6", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"tau_rigid_body", "tau_friction", "tau", "mass_matrix", "power_w"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  dynamics::Data data(robot.model);
  Eigen::VectorXd q(6), v(6), a(6);
  q << 0.1, -1.2, 1.3, -0.4, 0.5, 0.6;
  v << 0.3, -0.2, 0.1, 0.4, -0.5, 0.6;
  a << 1, -2, 3, -4, 5, -6;
  dynamics::Rnea(robot.model, data, q, v, a);
  const Eigen::VectorXd tau = data.tau;
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(j["tau"][i].get<double>(), tau(i));
    EXPECT_DOUBLE_EQ(j["tau_rigid_body"][i].get<double>(), data.tau_rigid_body(i));
    EXPECT_DOUBLE_EQ(j["tau_friction"][i].get<double>(), data.tau_friction(i));
  }
  const Eigen::MatrixXd m = dynamics::ComputeMassMatrix(robot.model, data, q);
  ASSERT_EQ(j["mass_matrix"].size(), 6u);
  for (int r_ = 0; r_ < 6; ++r_) {
    for (int c = 0; c < 6; ++c) EXPECT_DOUBLE_EQ(j["mass_matrix"][r_][c].get<double>(), m(r_, c));
  }
  EXPECT_DOUBLE_EQ(j["power_w"].get<double>(),
                   dynamics::ElectricalPower<double>(robot.model, v, tau).total());
}

TEST(DynamicsCommand, DefaultsVelocityAndAccelerationToZero) {
  const Result r = RunCli({"dynamics", "--robot", "pendulum", "--q", "0.5", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["tau"][0].get<double>(), 14.7 * std::sin(0.5), 1e-12);
  EXPECT_DOUBLE_EQ(j["power_w"].get<double>(), std::pow(14.7 * std::sin(0.5), 2));
}

TEST(DynamicsCommand, HumanReadableOutput) {
  const Result r = RunCli({"dynamics", "--robot", "scara", "--q", "0,1", "--v=-1,0.5"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("joint2"), std::string::npos);
  EXPECT_NE(r.out.find("mass matrix"), std::string::npos);
}

void ExpectRefused(const std::vector<std::string>& args, int code, const std::string& needle) {
  const Result r = RunCli(args);
  EXPECT_EQ(r.code, code) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(DynamicsCommand, RefusesBadInput) {
  ExpectRefused({"dynamics", "--robot", "ur5e", "--q", "1,2,3,4,5"}, 1,
                "--q has 5 entries, the ur5e has 6 joints");
  ExpectRefused({"dynamics", "--robot", "ur5e", "--q", "1,2,3,4,5,6", "--v", "1"}, 1,
                "--v has 1 entry, the ur5e has 6 joints");
  ExpectRefused({"dynamics", "--robot", "scara", "--q", "1,nan"}, 1,
                "--q entry 2 ('nan') is not finite");
  ExpectRefused({"dynamics", "--robot", "scara", "--q", "1,inf"}, 1, "not finite");
  ExpectRefused({"dynamics", "--robot", "scara", "--q", "1,abc"}, 1,
                "--q entry 2 ('abc') is not a number");
  ExpectRefused({"dynamics", "--robot", "scara", "--q", "1,"}, 1, "is not a number");
  ExpectRefused({"dynamics", "--robot", "nobot", "--q", "1"}, 1, "unknown robot 'nobot'");
  ExpectRefused({"dynamics", "--robot", "/nonexistent/x.urdf", "--q", "1"}, 1, "does not exist");
  ExpectRefused({"dynamics", "--q", "1"}, 2, "--robot is required");
  ExpectRefused({}, 2, "subcommand is required");

  const auto dir = std::filesystem::temp_directory_path() / "ecotraj_cli_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "broken.urdf") << "<robot name='x'><link name='a'></robot>";
  ExpectRefused({"dynamics", "--robot", (dir / "broken.urdf").string(), "--q", "1"}, 1,
                "is not valid URDF");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ecotraj::cli
