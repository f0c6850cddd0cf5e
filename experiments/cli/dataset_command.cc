// ecotraj dataset: residual datasets from a grid config (ocp/dataset/), with the evaluation sets.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <thread>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/cli/commands.h"
#include "ecotraj/experiments/cli/parse.h"
#include "ecotraj/experiments/common/arguments.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/evaluation_set.h"
#include "ecotraj/ocp/dataset/generate.h"
#include "ecotraj/ocp/dataset/grid.h"
#include "ecotraj/ocp/dataset/merge.h"

namespace ecotraj::cli {
namespace {

class DatasetCommand : public Command {
 public:
  explicit DatasetCommand(CLI::App& root)
      : Command(root, "dataset",
                "Generate the residual dataset of a grid config and its evaluation sets (oracle "
                "+ SUNDIALS verification)") {
    robot_.Add(app_);
    app_->add_option("--config", config_,
                     "dataset config (default: experiments/datasets/ROBOT.json)");
    app_->add_option("--out", out_, "output directory")->required();
    app_->add_option("--threads", threads_, "worker threads")->capture_default_str();
    app_->add_option("--shard", shard_, "compute only slice i of N (i/N, 0-based)");
    app_->add_option("--merge", merge_, "comma-separated shard directories to merge into --out");
    app_->add_option("--sets", sets_, "comma-separated: grid, inside, outside")
        ->capture_default_str();
  }

  int Run(std::ostream& out, std::ostream& err) const override {
    const dynamics::Robot robot = robot_.Load();
    const std::string config_path =
        config_.empty() ? ocp::DatasetConfigDirectory() + "/" + robot.name + ".json" : config_;
    const ocp::DatasetConfig config = ocp::ReadDatasetConfig(config_path);
    ocp::GenerateOptions options;
    if (threads_ < 1) throw InputError("--threads must be >= 1");
    options.threads = threads_;
    if (!shard_.empty()) {
      int i = -1, n = -1;
      char tail = 0;
      if (std::sscanf(shard_.c_str(), "%d/%d%c", &i, &n, &tail) != 2 || n < 1 || i < 0 || i >= n) {
        throw InputError("--shard '" + shard_ + "' must be i/N with 0 <= i < N");
      }
      options.shard_index = i;
      options.shard_count = n;
    }
    std::vector<std::string> sets;
    for (const std::string& s : experiments::SplitCommas(sets_)) {
      if (s != "grid" && s != "inside" && s != "outside") {
        throw InputError("--sets: unknown set '" + s + "' (grid, inside, outside)");
      }
      sets.push_back(s);
    }
    if (sets.empty())
      throw InputError("--sets is empty (give one or more of grid, inside, outside)");
    int exit_code = 0;
    for (const std::string& set : sets) {
      const std::string dir = set == "grid" ? out_ : (std::filesystem::path(out_) / set).string();
      ocp::GridExpansion tasks;
      if (set == "grid") {
        tasks = ocp::ExpandGrid(config, robot);
      } else {
        const ocp::EvaluationSetConfig& e = set == "inside" ? config.inside : config.outside;
        if (e.count == 0) continue;
        tasks = ocp::DrawEvaluationSet(config, robot, e);
      }
      if (!merge_.empty()) {
        std::vector<std::string> shards;
        for (const std::string& d : experiments::SplitCommas(merge_)) {
          shards.push_back(set == "grid" ? d : (std::filesystem::path(d) / set).string());
        }
        ocp::MergeShards(shards, dir);
      }
      experiments::Progress progress(err, config.system + " " + set, "trajectories");
      options.progress = [&progress](int done, int total) { progress(done, total); };
      const ocp::DatasetSummary s = ocp::GenerateDataset(config, robot, tasks, dir, options);
      out << config.system << " " << set << ": " << s.trajectories << " trajectories, " << s.samples
          << " samples, " << s.failed << " failed, " << tasks.skipped.size() << " poses skipped; "
          << s.computed << " solved in this run in " << std::fixed << std::setprecision(1)
          << s.wall_time_s << " s; "
          << (s.complete ? "files written to " + dir : std::string("partial (shard)")) << "\n";
      if (s.failed > 0) exit_code = 3;
    }
    return exit_code;
  }

 private:
  RobotOptions robot_;
  std::string config_, out_, shard_, merge_;
  std::string sets_ = "grid,inside,outside";
  int threads_ = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
};

}  // namespace

std::unique_ptr<Command> AddDatasetCommand(CLI::App& root) {
  return std::make_unique<DatasetCommand>(root);
}

}  // namespace ecotraj::cli
