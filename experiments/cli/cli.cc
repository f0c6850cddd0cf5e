#include "experiments/cli/cli.h"

#include <CLI/CLI.hpp>
#include <ostream>

#include "dynamics/urdf_chain.h"
#include "experiments/cli/commands.h"
#include "experiments/cli/parse.h"
#include "learning/nn_ensemble.h"
#include "learning/residual_dataset.h"
#include "ocp/dataset.h"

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
    } catch (const InputError& e) {
      err << "error: " << e.what() << "\n";
      return 1;
    } catch (const learning::LearningDataError& e) {
      err << "error: " << e.what() << "\n";
      return 1;
    } catch (const learning::ModelFileError& e) {
      err << "error: " << e.what() << "\n";
      return 1;
    } catch (const ocp::DatasetError& e) {
      err << "error: " << e.what() << "\n";
      return 1;
    } catch (const dynamics::RobotDescriptionError& e) {
      err << "error: " << e.what() << "\n";
      return 1;
    } catch (const std::exception& e) {
      err << "error: " << e.what() << "\n";
      return 1;
    }
  }
  return 2;
}

}  // namespace ecotraj::cli
