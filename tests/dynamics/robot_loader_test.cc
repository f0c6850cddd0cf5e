// Loading robots: shipped models, user paths, and refusal of bad descriptions.
#include "ecotraj/dynamics/robot_loader.h"

#include <gtest/gtest.h>

#include <kdl/chain.hpp>

#include "tests/common/files.h"
#include "tests/common/robots.h"

namespace ecotraj::dynamics {
namespace {

using test::kOneJointActuators;
using test::kUrdfLimit;
using test::Urdf;
using test::UrdfJoint;
using test::UrdfLink;
void ExpectError(const std::string& urdf, const std::string& actuators, const std::string& needle) {
  try {
    LoadRobotFromStrings(urdf, actuators);
    FAIL() << "no error; expected one mentioning '" << needle << "'";
  } catch (const RobotDescriptionError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(RobotLoader, ShippedRobotsLoad) {
  EXPECT_EQ(ShippedRobotNames(), (std::vector<std::string>{"pendulum", "scara", "ur5e"}));
  const Robot ur5e = LoadRobot("ur5e");
  EXPECT_EQ(ur5e.model.nv(), 6);
  EXPECT_EQ(ur5e.model.tool_frame, "tool0");
  EXPECT_EQ(ur5e.kdl_chain->getNrOfJoints(), 6u);
  EXPECT_EQ(ur5e.kdl_chain->getNrOfSegments(), 9u);  // 6 joints + 3 fixed
  EXPECT_NEAR(ur5e.model.limits[2].upper, M_PI, 1e-15);
  EXPECT_NEAR(ur5e.model.limits[3].effort, 28.0, 1e-15);
  // r = R_a / (k_t N)^2 from the motor values.
  EXPECT_NEAR(ur5e.model.actuators[0].r, 0.30 / std::pow(0.125 * 101, 2), 1e-15);
  const Robot pendulum = LoadRobot("pendulum");
  EXPECT_EQ(pendulum.model.nv(), 1);
  EXPECT_TRUE(std::isinf(pendulum.model.limits[0].upper));  // continuous joint
  EXPECT_DOUBLE_EQ(pendulum.model.actuators[0].r, 1.0);
}

TEST(RobotLoader, ResolvesUserPaths) {
  const test::TempDir dir("loader_test");
  test::WriteBytes(dir / "arm.urdf",
                   Urdf(UrdfLink("base") + UrdfJoint("j1", "revolute", "base", "l1", kUrdfLimit) +
                        UrdfLink("l1")));
  test::WriteBytes(dir / "arm.actuators.json", kOneJointActuators);
  const Robot robot = LoadRobot(dir / "arm.urdf");
  EXPECT_EQ(robot.model.nv(), 1);
  EXPECT_EQ(robot.actuator_path, dir / "arm.actuators.json");
}

TEST(RobotLoader, FixedJointsAreMergedIntoTheirBody) {
  // A 1 kg link and a 1 kg fixed child 0.2 m further along x: one body of 2 kg, CoM at x = 0.1.
  const std::string fixed =
      "<joint name=\"f\" type=\"fixed\"><parent link=\"l1\"/><child link=\"l2\"/>"
      "<origin xyz=\"0.2 0 0\"/></joint>";
  const Robot robot = LoadRobotFromStrings(
      Urdf(UrdfLink("base") + UrdfJoint("j1", "revolute", "base", "l1", kUrdfLimit) +
           UrdfLink("l1") + fixed + UrdfLink("l2")),
      kOneJointActuators);
  ASSERT_EQ(robot.model.nv(), 1);
  EXPECT_DOUBLE_EQ(robot.model.bodies[0].mass, 2.0);
  EXPECT_NEAR(robot.model.bodies[0].com.x(), 0.1, 1e-15);
  EXPECT_NEAR(robot.model.bodies[0].inertia(2, 2), 0.2 + 2 * 0.01, 1e-15);
  EXPECT_NEAR(robot.model.tool_placement.translation().x(), 0.2, 1e-15);
}

TEST(RobotLoader, RefusesBadUrdf) {
  EXPECT_THROW(LoadRobot("/nonexistent/robot.urdf"), RobotDescriptionError);
  EXPECT_THROW(LoadRobot("no_such_robot"), RobotDescriptionError);
  ExpectError("<robot name=", kOneJointActuators, "not valid URDF");
  // Text that is not UTF-8: a truncated sequence at the end once made TinyXML (under urdfdom)
  // read past the end of the text; a stray continuation byte, an overlong form.
  const std::string one_joint = Urdf(
      UrdfLink("base") + UrdfJoint("j1", "revolute", "base", "l1", kUrdfLimit) + UrdfLink("l1"));
  const std::string cut = "<robot name=\"r\"><link name=\"base\"/><axis xyz=\"\xe8\x03";
  ExpectError(cut, kOneJointActuators,
              "is not valid UTF-8 (byte " + std::to_string(cut.size() - 2));
  ExpectError("\x80" + one_joint, kOneJointActuators, "is not valid UTF-8 (byte 0)");
  ExpectError(one_joint + "<!-- \xc0\xaf -->", kOneJointActuators,
              "is not valid UTF-8 (byte " + std::to_string(one_joint.size() + 5));
  // Well-formed UTF-8 (2, 3 and 4 bytes) is accepted.
  EXPECT_NO_THROW(LoadRobotFromStrings(
      one_joint + "<!-- \xc3\xa9 \xe2\x82\xac \xf0\x9f\xa4\x96 -->", kOneJointActuators));
  ExpectError(Urdf(UrdfLink("base") + UrdfJoint("j1", "prismatic", "base", "l1", kUrdfLimit) +
                   UrdfLink("l1")),
              kOneJointActuators, "joint 'j1' is prismatic");
  ExpectError(Urdf(UrdfLink("base") + UrdfJoint("j1", "floating", "base", "l1") + UrdfLink("l1")),
              kOneJointActuators, "floating");
  ExpectError(
      Urdf(UrdfLink("base") + UrdfJoint("j1", "revolute", "base", "l1", kUrdfLimit) +
           UrdfLink("l1") + UrdfJoint("j2", "revolute", "base", "l2", kUrdfLimit) + UrdfLink("l2")),
      kOneJointActuators, "link 'base' has 2 child joints");
  // A joint whose parent is its own child: urdfdom accepts the loop (and its links, which hold
  // each other, once leaked); the chain from the root never reaches l2.
  ExpectError(
      Urdf(UrdfLink("base") + UrdfJoint("j1", "revolute", "base", "l1", kUrdfLimit) +
           UrdfLink("l1") + UrdfJoint("j2", "revolute", "l2", "l2", kUrdfLimit) + UrdfLink("l2")),
      kOneJointActuators,
      "link 'l2' is not connected to the root link 'base' (its joints form a loop)");
  ExpectError(Urdf(UrdfLink("base") + UrdfJoint("f", "fixed", "base", "l1") + UrdfLink("l1")), "{}",
              "no revolute or continuous joint");
}

// urdfdom accepts links and joints that are not a tree; the loader names the link.
TEST(RobotLoader, RefusesLinksThatAreNotATree) {
  const std::string links = UrdfLink("base") + UrdfLink("a") + UrdfLink("b");
  const auto joint = [](const char* name, const char* parent, const char* child) {
    return UrdfJoint(name, "revolute", parent, child, kUrdfLimit);
  };
  // Link b is the child of j2 and j3.
  ExpectError(
      Urdf(links + joint("j1", "base", "a") + joint("j2", "a", "b") + joint("j3", "base", "b")),
      kOneJointActuators, "not a tree: link 'b' is the child of two joints ('j2', 'j3')");
  // A loop away from the root: a and b are each other's child (urdfdom then took base alone).
  ExpectError(Urdf(links + joint("j1", "a", "b") + joint("j2", "b", "a")), kOneJointActuators,
              "not a tree: link 'a' is not connected to the root link 'base'");
  // A loop back into the chain: base -> a -> b -> c -> b.
  ExpectError(Urdf(UrdfLink("base") + UrdfLink("a") + UrdfLink("b") + UrdfLink("c") +
                   joint("j1", "base", "a") + joint("j2", "a", "b") + joint("j3", "b", "c") +
                   joint("j4", "c", "b")),
              kOneJointActuators, "link 'b' is the child of two joints ('j2', 'j4')");
}

TEST(RobotLoader, RefusesBadActuatorFiles) {
  const std::string urdf = Urdf(
      UrdfLink("base") + UrdfJoint("j1", "revolute", "base", "l1", kUrdfLimit) + UrdfLink("l1"));
  ExpectError(urdf, "{not json", "not valid JSON");
  ExpectError(urdf, R"({"format": "ecotraj-actuators", "version": 1,
      "joints": {"j1": {"r": 1e999}}})",
              "not valid JSON");  // beyond a double's range
  ExpectError(urdf, R"({"format": "ecotraj-actuators", "version": 1, "joints": {}})",
              "joint 'j1' is missing");
  ExpectError(urdf, R"({"format": "ecotraj-actuators", "version": 1,
      "joints": {"j1": {"r": 1}, "j9": {"r": 1}}})",
              "unknown joint 'j9'");
  ExpectError(urdf, R"({"format": "ecotraj-actuators", "version": 1,
      "joints": {"j1": {"r": -1}}})",
              "'r' = -1 is negative");
  ExpectError(urdf, R"({"format": "ecotraj-actuators", "version": 1,
      "joints": {"j1": {"r": 1, "viscous": 0.1}}})",
              "unknown key 'viscous'");
  ExpectError(urdf, R"({"format": "ecotraj-actuators", "version": 1,
      "joints": {"j1": {"r": 1, "coulomb_friction_nm": 1}}})",
              "coulomb_smoothing");
  ExpectError(urdf, R"({"format": "ecotraj-actuators", "version": 2, "joints": {}})", "version");
  ExpectError(urdf, R"({"format": "ecotraj-actuators", "version": 1,
      "joints": {"j1": {"armature_resistance_ohm": 1}}})",
              "need");
}

}  // namespace
}  // namespace ecotraj::dynamics

namespace ecotraj::dynamics {
namespace {

std::string OneJointUrdf(const std::string& child_link) {
  return Urdf("<link name=\"base\"/>" + child_link +
              UrdfJoint("j1", "revolute", "base", "l1", kUrdfLimit));
}

TEST(RobotLoader, RefusesAMalformedInertialInsteadOfDroppingIt) {
  std::string link = UrdfLink("l1");
  link.replace(link.find("value=\"1\""), 9, "value=\"nan\"");
  ExpectError(OneJointUrdf(link), kOneJointActuators, "mass [nan]");
}

TEST(RobotLoader, RefusesAJointThatMovesNoInertia) {
  // No <inertial>: M = 0, no forward dynamics.
  ExpectError(OneJointUrdf("<link name=\"l1\"/>"), kOneJointActuators, "moves no inertia");
  // A point mass on the joint's own axis: no inertia about it either.
  const std::string on_axis = R"(<link name="l1"><inertial><origin xyz="0 0 0.3"/><mass value="2"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0"/></inertial></link>)";
  ExpectError(OneJointUrdf(on_axis), kOneJointActuators, "moves no inertia");
  // Rotor inertia alone makes it a valid (if odd) actuator-only joint.
  EXPECT_NO_THROW(LoadRobotFromStrings(OneJointUrdf("<link name=\"l1\"/>"),
                                       R"({"format": "ecotraj-actuators", "version": 1,
      "joints": {"j1": {"r": 1.0, "gear_ratio": 10, "rotor_inertia_kgm2": 1e-4}}})"));
}

TEST(RobotLoader, RefusesDuplicateKeysInTheActuatorFile) {
  ExpectError(OneJointUrdf(UrdfLink("l1")), R"({"format": "ecotraj-actuators", "version": 1,
      "joints": {"j1": {"r": 1.0, "r": 2.0}}})",
              "key 'r' appears twice in /joints/j1");
  ExpectError(OneJointUrdf(UrdfLink("l1")), R"({"format": "ecotraj-actuators", "version": 1,
      "version": 1, "joints": {"j1": {"r": 1.0}}})",
              "key 'version' appears twice in the top-level object");
}

TEST(RobotLoader, RefusesChainsBeyondTheDocumentedSizes) {
  auto chain = [](int joints) {
    std::string body = "<link name=\"l0\"/>";
    for (int i = 1; i <= joints; ++i) {
      body += UrdfLink("l" + std::to_string(i)) + UrdfJoint("j" + std::to_string(i), "continuous",
                                                            "l" + std::to_string(i - 1),
                                                            "l" + std::to_string(i));
    }
    return Urdf(body);
  };
  ExpectError(chain(kMaxMovableJoints + 1), kOneJointActuators,
              std::to_string(kMaxMovableJoints + 1) + " movable joints");
  ExpectError(chain(kMaxChainJoints + 50), kOneJointActuators,
              "more than " + std::to_string(kMaxChainJoints) + " joints");
  ExpectError(std::string(kMaxUrdfBytes + 1, ' '), kOneJointActuators, "bytes");
}

// One revolute joint j1 with kUrdfLimit ([-1, 1] rad, 10 N m, 1 rad/s) and the actuator entry
// `joint` for it.
Robot OneJoint(const std::string& joint, const std::string& limit = kUrdfLimit) {
  return LoadRobotFromStrings(
      Urdf(UrdfLink("base") + UrdfJoint("j1", "revolute", "base", "l1", limit) + UrdfLink("l1")),
      R"({"format": "ecotraj-actuators", "version": 1, "joints": {"j1": )" + joint + "}}");
}

TEST(RobotLoaderLimits, ReadsTheUrdfLimits) {
  const JointLimits l = OneJoint(R"({"r": 1})").model.limits[0];
  EXPECT_EQ(l.lower, -1.0);
  EXPECT_EQ(l.upper, 1.0);
  EXPECT_EQ(l.effort, 10.0);
  EXPECT_EQ(l.velocity, 1.0);
  EXPECT_TRUE(l.has_effort() && l.has_velocity() && l.has_lower() && l.has_upper());
  const Robot ur5e = LoadRobot("ur5e");
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(ur5e.model.limits[i].effort, i < 3 ? 150.0 : 28.0);
    EXPECT_NEAR(ur5e.model.limits[i].velocity, M_PI, 1e-15);
  }
  // Continuous joint: no position limits; a missing effort/velocity is 0 = none.
  const JointLimits pendulum = LoadRobot("pendulum").model.limits[0];
  EXPECT_FALSE(pendulum.has_lower() || pendulum.has_upper());
  EXPECT_EQ(pendulum.effort, 100.0);
  const JointLimits none =
      OneJoint(R"({"r": 1})", "<limit lower=\"-1\" upper=\"1\" effort=\"0\" velocity=\"0\"/>")
          .model.limits[0];
  EXPECT_FALSE(none.has_effort() || none.has_velocity());
}

TEST(RobotLoaderLimits, ActuatorFileOverridesTheUrdf) {
  const JointLimits l = OneJoint(R"({"r": 1, "effort_limit_nm": 2.5, "velocity_limit_rad_s": 0.75,
                   "position_lower_rad": -0.5, "position_upper_rad": 2})")
                            .model.limits[0];
  EXPECT_EQ(l.effort, 2.5);
  EXPECT_EQ(l.velocity, 0.75);
  EXPECT_EQ(l.lower, -0.5);
  EXPECT_EQ(l.upper, 2.0);
  // 0 removes a limit; one side of the range alone keeps the other from the URDF.
  const JointLimits off =
      OneJoint(R"({"r": 1, "effort_limit_nm": 0, "position_upper_rad": 0.5})").model.limits[0];
  EXPECT_FALSE(off.has_effort());
  EXPECT_EQ(off.velocity, 1.0);
  EXPECT_EQ(off.lower, -1.0);
  EXPECT_EQ(off.upper, 0.5);
}

TEST(RobotLoaderLimits, RefusesMalformedLimitsByName) {
  const std::string urdf = Urdf(
      UrdfLink("base") + UrdfJoint("j1", "revolute", "base", "l1", kUrdfLimit) + UrdfLink("l1"));
  auto json = [](const std::string& joint) {
    return R"({"format": "ecotraj-actuators", "version": 1, "joints": {"j1": )" + joint + "}}";
  };
  ExpectError(urdf, json(R"({"r": 1, "effort_limit_nm": -1})"),
              "'effort_limit_nm' = -1 is negative");
  ExpectError(urdf, json(R"({"r": 1, "velocity_limit_rad_s": -0.5})"),
              "'velocity_limit_rad_s' = -0.5 is negative");
  ExpectError(urdf, json(R"({"r": 1, "velocity_limit_rad_s": "fast"})"),
              "'velocity_limit_rad_s' must be a number");
  ExpectError(urdf, json(R"({"r": 1, "position_lower_rad": 2})"),
              "joint 'j1': position lower limit 2 rad is above the upper limit 1 rad");
  ExpectError(urdf, json(R"({"r": 1, "position_lower_rad": 0.5, "position_upper_rad": 0.2})"),
              "position lower limit 0.5 rad is above the upper limit 0.2 rad");
  ExpectError(urdf, json(R"({"r": 1, "position_upper_rad": null})"),
              "'position_upper_rad' must be a number");
  ExpectError(urdf, json(R"({"r": 1, "effort_limit": 5})"), "effort_limit");  // misspelt key
  // NaN (refused by urdfdom) and negative values in the URDF itself.
  const std::string nan_limit = "<limit lower=\"-1\" upper=\"1\" effort=\"nan\" velocity=\"1\"/>";
  ExpectError(Urdf(UrdfLink("base") + UrdfJoint("j1", "revolute", "base", "l1", nan_limit) +
                   UrdfLink("l1")),
              json(R"({"r": 1})"), "effort value (nan) is not a valid float");
  const std::string negative = "<limit lower=\"-1\" upper=\"1\" effort=\"5\" velocity=\"-2\"/>";
  ExpectError(
      Urdf(UrdfLink("base") + UrdfJoint("j1", "revolute", "base", "l1", negative) + UrdfLink("l1")),
      json(R"({"r": 1})"), "joint 'j1': the URDF's velocity limit");
}

}  // namespace
}  // namespace ecotraj::dynamics
