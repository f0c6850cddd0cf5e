#include "ecotraj/experiments/cli/commands.h"

#include <CLI/CLI.hpp>

#include "ecotraj/experiments/cli/parse.h"

namespace ecotraj::cli {

Command::Command(CLI::App& root, const std::string& name, const std::string& description)
    : app_(root.add_subcommand(name, description)) {}

void RobotOptions::Add(CLI::App* app) {
  AddOptional(app, "shipped robot name or path to a URDF");
  app->get_option("--robot")->required();
}

void RobotOptions::AddOptional(CLI::App* app, const std::string& robot_help) {
  app->add_option("--robot", robot, robot_help);
  app->add_option("--actuators", actuators, "actuator file (default: beside the URDF)");
}

dynamics::Robot RobotOptions::Load(const std::string& fallback) const {
  return dynamics::LoadRobot(robot.empty() ? fallback : robot, actuators);
}

void TaskOptions::Add(CLI::App* app) {
  app->add_option("--q0", q0, "start configuration, comma-separated (rad)")->required();
  app->add_option("--qf", qf, "goal configuration (rad)")->required();
  app->add_option("--tf", tf, "duration (s)")->required();
}

ocp::Task TaskOptions::Parse() const {
  return {ParseVector(q0, "--q0"), ParseVector(qf, "--qf"), tf};
}

}  // namespace ecotraj::cli
