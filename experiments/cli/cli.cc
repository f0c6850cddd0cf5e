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
