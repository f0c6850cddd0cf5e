// `ecotraj dynamics`: JSON keys and values (against the library, and among themselves on every
// shipped robot), and refusal of bad input with exit status 1.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "tests/common/files.h"
#include "tests/common/json.h"
#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli {
namespace {

using testing::RunCli;
using Result = testing::CliResult;

// The JSON's values among themselves: tau = tau_rigid_body + tau_friction, the friction torque
// f_v v + f_c tanh(v / eps) per joint, power = joule + mechanical with joule = sum r tau^2 and
// mechanical = sum v tau, a symmetric positive definite mass matrix, one name per joint.
void ExpectConsistent(const nlohmann::json& j, const dynamics::Model& model,
                      const Eigen::VectorXd& v) {
  const int n = model.nv();
  ASSERT_TRUE(test::HasKeys(j, {"robot", "joint_names", "tau_rigid_body", "tau_friction", "tau",
                                "mass_matrix", "power_w", "joule_power_w", "mechanical_power_w"}));
  EXPECT_EQ(j["joint_names"].get<std::vector<std::string>>(), model.joint_names);
  const Eigen::VectorXd tau = test::ToVector(j["tau"]), rigid = test::ToVector(j["tau_rigid_body"]),
                        friction = test::ToVector(j["tau_friction"]);
  ASSERT_EQ(tau.size(), n);
  ASSERT_EQ(rigid.size(), n);
  ASSERT_EQ(friction.size(), n);
  double joule = 0, mechanical = 0;
  for (int i = 0; i < n; ++i) {
    const dynamics::Actuator& act = model.actuators[i];
    EXPECT_NEAR(tau(i), rigid(i) + friction(i), 1e-12 * std::max(1.0, std::abs(tau(i)))) << i;
    const double expected_friction =
        act.viscous_friction * v(i) +
        (act.coulomb_friction > 0 ? act.coulomb_friction * std::tanh(v(i) / act.coulomb_smoothing)
                                  : 0.0);
    EXPECT_NEAR(friction(i), expected_friction, 1e-12) << i;
    joule += act.r * tau(i) * tau(i);
    mechanical += v(i) * tau(i);
  }
  const double power = j["power_w"], joule_w = j["joule_power_w"],
               mechanical_w = j["mechanical_power_w"];
  EXPECT_NEAR(power, joule_w + mechanical_w, 1e-12 * std::max(1.0, std::abs(power)));
  EXPECT_NEAR(joule_w, joule, 1e-12 * std::max(1.0, joule));
  EXPECT_NEAR(mechanical_w, mechanical, 1e-12 * std::max(1.0, std::abs(mechanical)));
  ASSERT_EQ(j["mass_matrix"].size(), static_cast<std::size_t>(n));
  Eigen::MatrixXd m(n, n);
  for (int r = 0; r < n; ++r) m.row(r) = test::ToVector(j["mass_matrix"][r]).transpose();
  EXPECT_LE((m - m.transpose()).cwiseAbs().maxCoeff(), 1e-12 * m.cwiseAbs().maxCoeff());
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(m).info(), Eigen::Success) << "not positive definite";
}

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
  ExpectConsistent(j, robot.model, v);
}

TEST(DynamicsCommand, DefaultsVelocityAndAccelerationToZero) {
  const Result r = RunCli({"dynamics", "--robot", "pendulum", "--q", "0.5", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["tau"][0].get<double>(), 14.7 * std::sin(0.5), 1e-12);
  EXPECT_DOUBLE_EQ(j["power_w"].get<double>(), std::pow(14.7 * std::sin(0.5), 2));
  // At rest: no friction, no mechanical power, the torque is gravity's alone.
  EXPECT_EQ(j["tau_friction"][0].get<double>(), 0.0);
  EXPECT_EQ(j["mechanical_power_w"].get<double>(), 0.0);
  EXPECT_EQ(j["tau"][0].get<double>(), j["tau_rigid_body"][0].get<double>());
  ExpectConsistent(j, dynamics::LoadRobot("pendulum").model, Eigen::VectorXd::Zero(1));
}

TEST(DynamicsCommand, JsonIsConsistentOnEveryShippedRobot) {
  for (const std::string& name : dynamics::ShippedRobotNames()) {
    SCOPED_TRACE(name);
    const dynamics::Robot robot = dynamics::LoadRobot(name);
    const int n = robot.model.nv();
    Eigen::VectorXd q(n), v(n), a(n);
    for (int i = 0; i < n; ++i) q(i) = 0.3 - 0.2 * i, v(i) = 0.5 - 0.3 * i, a(i) = 1.0 + i;
    const auto text = [](const Eigen::VectorXd& x) {
      std::ostringstream os;
      os.precision(17);
      for (int i = 0; i < x.size(); ++i) os << (i ? "," : "") << x(i);
      return os.str();
    };
    const Result r = RunCli({"dynamics", "--robot", name, "--q", text(q), "--v=" + text(v),
                             "--a=" + text(a), "--json"});
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = test::ParseJson(r.out);
    EXPECT_EQ(j["robot"], robot.name);
    ExpectConsistent(j, robot.model, v);
  }
}

TEST(DynamicsCommand, HumanReadableOutput) {
  const Result r = RunCli({"dynamics", "--robot", "scara", "--q", "0,1", "--v=-1,0.5"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("joint2"), std::string::npos);
  EXPECT_NE(r.out.find("mass matrix"), std::string::npos);
}

TEST(DynamicsCommand, RefusesBadInput) {
  const auto refused = [](const std::vector<std::string>& args, int code,
                          const std::string& message) {
    EXPECT_TRUE(testing::Refused(RunCli(args), code, message));
  };
  refused({"dynamics", "--robot", "ur5e", "--q", "1,2,3,4,5"}, 1,
          "--q has 5 entries, the ur5e has 6 joints");
  refused({"dynamics", "--robot", "ur5e", "--q", "1,2,3,4,5,6", "--v", "1"}, 1,
          "--v has 1 entry, the ur5e has 6 joints");
  refused({"dynamics", "--robot", "scara", "--q", "1,nan"}, 1, "--q entry 2 ('nan') is not finite");
  refused({"dynamics", "--robot", "scara", "--q", "1,inf"}, 1, "not finite");
  refused({"dynamics", "--robot", "scara", "--q", "1,abc"}, 1,
          "--q entry 2 ('abc') is not a number");
  refused({"dynamics", "--robot", "scara", "--q", "1,"}, 1, "is not a number");
  refused({"dynamics", "--robot", "nobot", "--q", "1"}, 1, "unknown robot 'nobot'");
  refused({"dynamics", "--robot", "/nonexistent/x.urdf", "--q", "1"}, 1, "does not exist");
  refused({"dynamics", "--q", "1"}, 2, "--robot is required");
  refused({}, 2, "subcommand is required");

  const test::TempDir dir("cli_dynamics");
  test::WriteBytes(dir / "broken.urdf", "<robot name='x'><link name='a'></robot>");
  refused({"dynamics", "--robot", dir / "broken.urdf", "--q", "1"}, 1, "is not valid URDF");
}

}  // namespace
}  // namespace ecotraj::cli
