// Plans per second of `ecotraj plan --tasks` (the command line, in-process) for the UR5e: the NN
// ensemble 6 x (100-100) and the GP (100 inducing points, 10 samples) of benchmark_models.h, on
// N seeded tasks inside the training box (TaskSampler), with 1 and 2 threads, the limit check on
// (the command's default) and off, and the command's other defaults (100 Hz output, one polish
// step). Prints the command's own figures: plans/s of the planning loop (loading excluded), per
// thread, per CPU second (the loop's CPU time over its threads: the cost of a plan on a machine
// shared with other work), and the wall time per plan of Planner::Plan and of the limit check in
// its thread; checks that
// plans.jsonl is the same for both thread counts.
//
//   ./build/experiments/benchmarks/plan_batch_benchmark [--tasks N] [--seed S]
//   ./build/experiments/benchmarks/plan_batch_benchmark --write-tasks FILE [--tasks N] [--seed S]
//       [--write-models DIR]
//       (only writes the tasks file, and DIR/nn.json, DIR/gp.json, for ecotraj plan --tasks FILE)
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/base/parallel_for.h"
#include "ecotraj/experiments/benchmarks/benchmark_models.h"
#include "ecotraj/experiments/cli/cli.h"
#include "ecotraj/experiments/cli/plan_batch.h"
#include "ecotraj/experiments/common/task_sampler.h"

namespace {

using namespace ecotraj;
namespace fs = std::filesystem;

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

int Usage() {
  std::cerr << "usage: plan_batch_benchmark [--tasks N] [--seed S] [--write-tasks FILE] "
               "[--write-models DIR]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int count = 2000;
  unsigned seed = 1;
  std::string write_tasks, write_models;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return Usage();
    if (a == "--tasks") {
      count = std::atoi(argv[++i]);
    } else if (a == "--seed") {
      seed = static_cast<unsigned>(std::strtoul(argv[++i], nullptr, 10));
    } else if (a == "--write-tasks") {
      write_tasks = argv[++i];
    } else if (a == "--write-models") {
      write_models = argv[++i];
    } else {
      return Usage();
    }
  }
  if (count < 1) return Usage();
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  experiments::TaskSampler sampler(robot, seed);
  std::vector<ocp::Task> tasks;
  for (int k = 0; k < count; ++k) tasks.push_back(sampler.Next());
  if (!write_tasks.empty() || !write_models.empty()) {
    if (!write_tasks.empty()) {
      WriteFileAtomically(write_tasks, cli::TasksCsv(tasks));
      std::cout << count << " ur5e tasks (seed " << seed << ") written to " << write_tasks << "\n";
    }
    if (!write_models.empty()) {
      const benchmarks::Setup setup = benchmarks::MakeSetup("ur5e");
      learning::SaveEnsemble(setup.ensemble, write_models + "/nn.json");
      learning::SaveGp(setup.gp, write_models + "/gp.json");
      std::cout << "ur5e models written to " << write_models << "/nn.json, gp.json\n";
    }
    return 0;
  }

  const fs::path dir =
      fs::temp_directory_path() / ("ecotraj_plan_batch_benchmark_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string tasks_file = (dir / "tasks.csv").string();
  WriteFileAtomically(tasks_file, cli::TasksCsv(tasks));
  const benchmarks::Setup setup = benchmarks::MakeSetup("ur5e");
  learning::SaveEnsemble(setup.ensemble, (dir / "nn.json").string());
  learning::SaveGp(setup.gp, (dir / "gp.json").string());

  std::printf("ur5e, %d tasks (TaskSampler seed %u), ecotraj plan --tasks, %d hardware threads\n",
              count, seed, HardwareThreads());
  std::printf("%-6s %-6s %7s %9s %15s %13s %9s %10s %7s\n", "model", "limits", "threads", "plans/s",
              "plans/s/thread", "plans/cpu-s", "plan us", "limits us", "load s");
  int code = 0;
  // "nn-f32": the NN ensemble with --float32 (single-precision network layers).
  for (const std::string model : {"nn", "nn-f32", "gp"}) {
    const bool f32 = model == "nn-f32";
    const std::string file = f32 ? "nn" : model;
    for (const char* limits : {"on", "off"}) {
      std::string first;
      for (const int threads : {1, 2}) {
        const std::string out =
            (dir / (model + "_" + limits + "_" + std::to_string(threads))).string();
        std::ostringstream so, se;
        std::vector<std::string> args = {"plan",     "--model",   (dir / (file + ".json")).string(),
                                         "--tasks",  tasks_file,  "--out-dir",
                                         out,        "--threads", std::to_string(threads),
                                         "--limits", limits,      "--json"};
        if (f32) args.push_back("--float32");
        const int rc = cli::Run(args, so, se);
        if (rc != 0 && rc != 3) {
          std::cerr << se.str();
          return 1;
        }
        const nlohmann::json j = nlohmann::json::parse(so.str());
        std::printf(
            "%-6s %-6s %7d %9.0f %15.0f %13.0f %9.1f %10.1f %7.3f   (%ld ok, %ld "
            "limits_violated)\n",
            model.c_str(), limits, threads, j["plans_per_s"].get<double>(),
            j["plans_per_s_per_thread"].get<double>(), j["plans_per_cpu_s"].get<double>(),
            j["plan_us"].get<double>(), j["limits_us"].get<double>(),
            j["load_time_s"].get<double>(), j["status_counts"]["ok"].get<long>(),
            j["status_counts"]["limits_violated"].get<long>());
        const std::string plans = ReadAll(out + "/plans.jsonl");
        if (first.empty()) {
          first = plans;
        } else if (plans != first) {
          std::printf("  plans.jsonl differs between 1 and %d threads\n", threads);
          code = 1;
        }
      }
    }
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  return code;
}
