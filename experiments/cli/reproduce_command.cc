// ecotraj reproduce: the whole chain (dataset -> training -> evaluation) for the paper's systems.
#include <CLI/CLI.hpp>
#include <chrono>
#include <iomanip>
#include <ostream>
#include <thread>

#include "ecotraj/experiments/cli/commands.h"
#include "ecotraj/experiments/cli/parse.h"
#include "ecotraj/experiments/reproduce/reproduce.h"
#include "ecotraj/ocp/dataset/config.h"

namespace ecotraj::cli {
namespace {

class ReproduceCommand : public Command {
 public:
  explicit ReproduceCommand(CLI::App& root)
      : Command(root, "reproduce",
                "Reproduce the paper's tables and figures: pendulum | scara | ur5e | all") {
    app_->add_option("system", system_, "pendulum, scara, ur5e or all")->required();
    app_->add_option("--out", options_.out, "output folder")->required();
    app_->add_option("--configs", options_.config_dir,
                     "folder of SYSTEM.json dataset configs (default: the shipped ones)");
    app_->add_option("--threads", options_.threads, "threads")->capture_default_str();
    app_->add_option("--bc-tasks", options_.bc_tasks,
                     "random tasks inside and far outside for the boundary check")
        ->capture_default_str();
    app_->add_option("--al-k", options_.al_k, "tasks added by active learning (0: skip)")
        ->capture_default_str();
    app_->add_flag("--quick", options_.quick, "small models and sets (a fast check)");
  }

  int Run(std::ostream& out, std::ostream& err) const override {
    experiments::ReproduceOptions options = options_;
    if (options.config_dir.empty()) {
      options.config_dir = ocp::DatasetConfigDirectory();
    }
    if (options.threads < 1) throw InputError("--threads must be >= 1");
    if (options.bc_tasks < 1) throw InputError("--bc-tasks must be >= 1");
    if (options.al_k < 0) throw InputError("--al-k must be >= 0");
    std::vector<std::string> systems;
    if (system_ == "all") {
      systems = {"pendulum", "scara", "ur5e"};
    } else if (system_ == "pendulum" || system_ == "scara" || system_ == "ur5e") {
      systems = {system_};
    } else {
      throw InputError("unknown system '" + system_ + "' (pendulum, scara, ur5e or all)");
    }
    const auto start = std::chrono::steady_clock::now();
    int code = 0;
    for (const std::string& s : systems) {
      err << "== " << s << " ==\n";
      code = std::max(code, experiments::Reproduce(s, options, out, err));
    }
    err << "reproduce " << system_ << ": " << std::fixed << std::setprecision(1)
        << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
        << " s in all\n";
    return code;
  }

 private:
  std::string system_;
  experiments::ReproduceOptions options_;
};

}  // namespace

std::unique_ptr<Command> AddReproduceCommand(CLI::App& root) {
  return std::make_unique<ReproduceCommand>(root);
}

}  // namespace ecotraj::cli
