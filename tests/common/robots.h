// Robot descriptions written inline by the tests: URDF snippets and the one-joint free inertia
// whose minimum-energy trajectories are known in closed form.
#pragma once

#include <cstdio>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"

namespace ecotraj::test {

/// An actuator file for one joint named j1 with r = 1 (gravity as the loader's default).
inline const char* const kOneJointActuators = R"({"format": "ecotraj-actuators", "version": 1,
  "joints": {"j1": {"r": 1.0}}})";

/// A joint limit element: [-1, 1] rad, 10 N m, 1 rad/s.
inline const char* const kUrdfLimit =
    "<limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/>";

/// A URDF document named `name` around `body` (links and joints).
inline std::string Urdf(const std::string& body, const std::string& name = "t") {
  return "<?xml version=\"1.0\"?><robot name=\"" + name + "\">" + body + "</robot>";
}

/// A link of 1 kg, centre of mass at its origin, inertia diag(0.1, 0.1, 0.1) kg m^2.
inline std::string UrdfLink(const std::string& name) {
  char buf[512];
  std::snprintf(buf, sizeof buf, R"(<link name="%s"><inertial><origin xyz="0 0 0"/><mass value="1"/>
  <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>)",
                name.c_str());
  return buf;
}

/// A joint 0.1 m above its parent's origin about z; `extra` goes inside the element (a limit).
inline std::string UrdfJoint(const std::string& name, const std::string& type,
                             const std::string& parent, const std::string& child,
                             const std::string& extra = "") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent +
         "\"/><child link=\"" + child +
         "\"/><origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/>"
         "<axis xyz=\"0 0 1\"/>" +
         extra + "</joint>";
}

/// One revolute joint j1 about z through the link's centre of mass (2.5 kg, izz given, q in
/// [-10, 10]), no gravity: the joint torque is u = I a + friction with I = izz plus the reflected
/// rotor inertia J_m N^2 of `joint_actuator` (the JSON object of j1 in the actuator file, e.g.
/// R"({"r": 1.5})"). With friction-free actuators the minimum-energy trajectory is the cubic.
inline dynamics::Robot FreeInertiaRobot(double izz, const std::string& joint_actuator) {
  char link[512];
  std::snprintf(link, sizeof link,
                R"(<link name="l1"><inertial><origin xyz="0 0 0"/><mass value="2.5"/>
  <inertia ixx="0.3" ixy="0" ixz="0" iyy="0.4" iyz="0" izz="%.17g"/></inertial></link>)",
                izz);
  const std::string urdf =
      std::string(R"(<?xml version="1.0"?><robot name="free_inertia"><link name="base"/>)") +
      R"(<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>)" +
      R"(<origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>)" +
      R"(<limit lower="-10" upper="10" effort="100" velocity="10"/></joint>)" + link + "</robot>";
  const std::string actuators =
      R"({"format": "ecotraj-actuators", "version": 1, "gravity_m_s2": [0, 0, 0],
          "joints": {"j1": )" +
      joint_actuator + "}}";
  return dynamics::LoadRobotFromStrings(urdf, actuators);
}

}  // namespace ecotraj::test
