// Sub-commands of the `ecotraj` command line (internal to experiments/cli). Each sub-command is a
// Command that registers itself with CLI11 and owns the variables its options are bound to; the
// options several commands take (the robot, the task) are the option groups below.
#pragma once

#include <iosfwd>
#include <memory>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/task.h"

namespace CLI {
class App;
}

namespace ecotraj::cli {

class Command {
 public:
  virtual ~Command() = default;
  /// The CLI11 sub-command this object registered.
  CLI::App* app() const { return app_; }
  /// Runs after a successful parse; returns the exit status (see cli.h).
  virtual int Run(std::ostream& out, std::ostream& err) const = 0;

 protected:
  /// Registers the sub-command `name` of `root`, described by `description` in --help; the
  /// derived constructor adds its options to app_.
  Command(CLI::App& root, const std::string& name, const std::string& description);

  CLI::App* const app_;
};

/// --robot (a shipped robot's name or the path of a URDF) and --actuators (an actuator file;
/// default: the one beside the URDF).
struct RobotOptions {
  /// Both options, --robot required.
  void Add(CLI::App* app);
  /// Both options, --robot optional and described by `robot_help`.
  void AddOptional(CLI::App* app, const std::string& robot_help);
  /// The robot of --robot, or of `fallback` when --robot was not given, with --actuators.
  dynamics::Robot Load(const std::string& fallback = "") const;

  std::string robot, actuators;
};

/// --q0, --qf (comma-separated, rad) and --tf (s), all required.
struct TaskOptions {
  void Add(CLI::App* app);
  /// The task as given; its sizes and values are for the caller to check (ocp::CheckTask).
  ocp::Task Parse() const;

  std::string q0, qf;
  double tf = 0.0;
};

std::unique_ptr<Command> AddDynamicsCommand(CLI::App& root);
std::unique_ptr<Command> AddSolveCommand(CLI::App& root);
std::unique_ptr<Command> AddDatasetCommand(CLI::App& root);
std::unique_ptr<Command> AddTrainCommand(CLI::App& root);
std::unique_ptr<Command> AddPlanCommand(CLI::App& root);
std::unique_ptr<Command> AddReproduceCommand(CLI::App& root);

}  // namespace ecotraj::cli
