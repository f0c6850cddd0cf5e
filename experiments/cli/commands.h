// Sub-commands of the `ecotraj` command line (internal to experiments/cli). Each sub-command is a
// Command that owns the variables its CLI11 options are bound to.
#pragma once

#include <iosfwd>
#include <memory>

namespace CLI {
class App;
}

namespace ecotraj::cli {

class Command {
 public:
  virtual ~Command() = default;
  /// The CLI11 sub-command this object registered.
  virtual CLI::App* app() const = 0;
  /// Runs after a successful parse; returns the exit status (see cli.h).
  virtual int Run(std::ostream& out, std::ostream& err) const = 0;
};

std::unique_ptr<Command> AddDynamicsCommand(CLI::App& root);
std::unique_ptr<Command> AddSolveCommand(CLI::App& root);
std::unique_ptr<Command> AddDatasetCommand(CLI::App& root);
std::unique_ptr<Command> AddTrainCommand(CLI::App& root);
std::unique_ptr<Command> AddPlanCommand(CLI::App& root);
std::unique_ptr<Command> AddReproduceCommand(CLI::App& root);

}  // namespace ecotraj::cli
