#include "ecotraj/experiments/cli/cli.h"

#include <CLI/CLI.hpp>
#include <ostream>

#include "ecotraj/experiments/cli/commands.h"

namespace ecotraj::cli {

int Run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App app{"ecotraj: near-minimum-energy fixed-time point-to-point trajectories", "ecotraj"};
  app.set_version_flag("--version", std::string("ecotraj ") + ECOTRAJ_VERSION);
  app.require_subcommand(1);
  std::vector<std::unique_ptr<Command>> commands;
  commands.push_back(AddDynamicsCommand(app));
  commands.push_back(AddSolveCommand(app));
  commands.push_back(AddDatasetCommand(app));
  commands.push_back(AddTrainCommand(app));
  commands.push_back(AddPlanCommand(app));
  commands.push_back(AddReproduceCommand(app));

  // Clearer words than CLI11's for two common slips: an unknown command (CLI11 says "A subcommand
  // is required") and "--opt=" with nothing after the '=' (CLI11 then takes the next argument,
  // or reports a different option as missing).
  if (!args.empty() && !args.front().empty() && args.front()[0] != '-') {
    bool known = false;
    std::string names;
    for (const auto& command : commands) {
      known = known || command->app()->get_name() == args.front();
      names += (names.empty() ? "" : ", ") + command->app()->get_name();
    }
    if (!known) {
      err << "error: unknown command '" << args.front() << "'; the commands are " << names
          << " (ecotraj --help)\n";
      return 2;
    }
  }
  for (const std::string& a : args) {
    if (a.size() > 3 && a.compare(0, 2, "--") == 0 && a.back() == '=') {
      err << "error: " << a << " has no value after the '='\n";
      return 2;
    }
  }

  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 consumes from the back
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e, out, err);
    return code == 0 ? 0 : 2;
  }
  for (const auto& command : commands) {
    if (!command->app()->parsed()) continue;
    try {
      return command->Run(out, err);
    } catch (const std::exception& e) {
      // Refused input (InputError, RobotDescriptionError, DatasetError, LearningDataError,
      // ModelFileError, InvalidArgument) and failed runs: one line naming the problem.
      err << "error: " << e.what() << "\n";
      return 1;
    }
  }
  return 2;
}

}  // namespace ecotraj::cli
