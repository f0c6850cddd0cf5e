// ecotraj dataset: residual datasets from a grid config (ocp/dataset/), with the evaluation sets.
#include <CLI/CLI.hpp>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <memory>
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
#include "ecotraj/ocp/dataset/mpi/mpi_generate.h"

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
    threads_option_ =
        app_->add_option("--threads", threads_,
                         "worker threads (per rank under mpirun, where the default is 1)")
            ->capture_default_str();
    app_->add_option("--shard", shard_,
                     "compute only slice i of N (i/N, 0-based), or 'slurm': i and N from a Slurm "
                     "job array (SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN, "
                     "SLURM_ARRAY_TASK_COUNT)");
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
    // Started by mpirun (or srun) as several ranks: the ranks share the tasks, one thread each
    // unless --threads says otherwise.
    const int ranks = ocp::mpi::LaunchedRanks();
    const bool on_ranks = ranks > 1;
    options.threads = on_ranks && threads_option_->count() == 0 ? 1 : threads_;
    if (on_ranks && (!shard_.empty() || !merge_.empty())) {
      throw InputError("--shard and --merge are for separate runs, not for ranks of one mpirun");
    }
    if (!shard_.empty()) ParseShard(shard_, &options);
    std::vector<std::string> sets;
    for (const std::string& s : experiments::SplitCommas(sets_)) {
      if (s != "grid" && s != "inside" && s != "outside") {
        throw InputError("--sets: unknown set '" + s + "' (grid, inside, outside)");
      }
      sets.push_back(s);
    }
    if (sets.empty())
      throw InputError("--sets is empty (give one or more of grid, inside, outside)");
    std::unique_ptr<ocp::mpi::Session> session;
    if (on_ranks) session = std::make_unique<ocp::mpi::Session>();
    const bool root = !session || session->rank() == 0;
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
      if (!root) {  // a worker rank: solves what rank 0 hands out, prints nothing
        if (!ocp::mpi::GenerateDatasetOnRanks(*session, config, robot, tasks, dir, options)
                 .complete) {
          break;  // rank 0 failed and reports it
        }
        continue;
      }
      experiments::Progress progress(err, config.system + " " + set, "trajectories");
      options.progress = [&progress](int done, int total) { progress(done, total); };
      const ocp::DatasetSummary s =
          session ? ocp::mpi::GenerateDatasetOnRanks(*session, config, robot, tasks, dir, options)
                  : ocp::GenerateDataset(config, robot, tasks, dir, options);
      out << config.system << " " << set << ": " << s.trajectories << " trajectories, " << s.samples
          << " samples, " << s.failed << " failed, " << tasks.skipped.size() << " poses skipped; "
          << s.computed << " solved in this run in " << std::fixed << std::setprecision(1)
          << s.wall_time_s << " s";
      if (session) out << " on " << session->size() << " ranks";
      out << "; " << (s.complete ? "files written to " + dir : std::string("partial (shard)"))
          << "\n";
      if (s.failed > 0) exit_code = 3;
    }
    return exit_code;
  }

 private:
  // --shard i/N, or "slurm": the array task's offset from the array's first and the count.
  static void ParseShard(const std::string& text, ocp::GenerateOptions* options) {
    int i = -1, n = -1;
    if (text == "slurm") {
      auto integer = [](const char* name, bool required, long fallback) {
        const char* value = std::getenv(name);
        if (value == nullptr || *value == '\0') {
          if (!required) return fallback;
          throw InputError(std::string("--shard slurm: ") + name +
                           " is not set (run inside a Slurm job array, sbatch --array)");
        }
        char* end = nullptr;
        errno = 0;
        const long v = std::strtol(value, &end, 10);
        if (*end != '\0' || errno != 0 || v < 0 || v > 1000000) {
          throw InputError(std::string("--shard slurm: ") + name + " = '" + value +
                           "' is not an integer in [0, 1000000]");
        }
        return v;
      };
      const long id = integer("SLURM_ARRAY_TASK_ID", true, 0);
      const long min = integer("SLURM_ARRAY_TASK_MIN", false, 0);
      const long count = integer("SLURM_ARRAY_TASK_COUNT", true, 0);
      i = static_cast<int>(id - min);
      n = static_cast<int>(count);
      if (n < 1 || i < 0 || i >= n) {
        throw InputError("--shard slurm: SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN = " +
                         std::to_string(id - min) +
                         " is not in [0, SLURM_ARRAY_TASK_COUNT = " + std::to_string(count) +
                         "): the array must be contiguous, e.g. --array=0-" +
                         std::to_string(std::max(count - 1, 0L)));
      }
    } else {
      char tail = 0;
      if (std::sscanf(text.c_str(), "%d/%d%c", &i, &n, &tail) != 2 || n < 1 || i < 0 || i >= n) {
        throw InputError("--shard '" + text + "' must be i/N with 0 <= i < N, or slurm");
      }
    }
    options->shard_index = i;
    options->shard_count = n;
  }

  RobotOptions robot_;
  CLI::Option* threads_option_ = nullptr;
  std::string config_, out_, shard_, merge_;
  std::string sets_ = "grid,inside,outside";
  int threads_ = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
};

}  // namespace

std::unique_ptr<Command> AddDatasetCommand(CLI::App& root) {
  return std::make_unique<DatasetCommand>(root);
}

}  // namespace ecotraj::cli
