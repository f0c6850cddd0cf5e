#include "ecotraj/ocp/dataset/generate.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <utility>
#include <vector>

#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/base/parallel_for.h"
#include "ecotraj/ocp/dataset/identity.h"
#include "ecotraj/ocp/dataset/meta_file.h"
#include "ecotraj/ocp/dataset/partial_store.h"
#include "ecotraj/ocp/dataset/samples_file.h"
#include "ecotraj/ocp/dataset/sampling.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::ocp {
namespace {

namespace fs = std::filesystem;

using Finished = FinishedTrajectory;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// This process's threads.
class ThreadFarm : public TaskFarm {
 public:
  explicit ThreadFarm(int threads) : threads_(threads) {}
  void Run(const std::vector<int>& todo, const std::function<FinishedTrajectory(int)>& solve_here,
           const std::function<void(FinishedTrajectory&&)>& finished) override {
    ParallelFor(static_cast<int>(todo.size()), threads_,
                [&](int k) { finished(solve_here(todo[k])); });
  }

 private:
  int threads_;
};

}  // namespace

FinishedTrajectory SolveDatasetTask(const DatasetConfig& config, const MinEnergyOracle& oracle,
                                    const GridTask& grid_task) {
  Finished out;
  TrajectoryRecord& r = out.record;
  r.traj = grid_task.index;
  r.task = grid_task.task;
  if (config.cartesian) {
    r.start_coordinates = grid_task.start_coordinates;
    r.goal_coordinates = grid_task.goal_coordinates;
  }
  OracleSolution s;
  try {
    s = oracle.Solve(grid_task.task);
  } catch (const std::exception& e) {
    r.failure = std::string("refused: ") + e.what();
    return out;
  }
  r.solved = true;
  r.status = ToString(s.status);
  r.iterations = s.iterations;
  r.energy_j = s.energy.energy_j;
  r.prior_energy_j = s.prior_energy.energy_j;
  r.verification = s.verification;
  if (!s.converged()) {
    r.failure = std::string("oracle ") + ToString(s.status) + ": " + s.message;
  } else if (!s.verification.integrated) {
    r.failure = "verification failed: " + s.verification.message;
  } else if (!(s.verification.terminal_position_error <= config.max_terminal_position_error)) {
    r.failure = "verification terminal position error " +
                FormatExact(s.verification.terminal_position_error) + " rad > " +
                FormatExact(config.max_terminal_position_error);
  }
  if (!r.ok()) return out;
  const SampleRows rows =
      SampleTrajectory(grid_task.task, *s.trajectory, config.sample_rate_hz, grid_task.index);
  out.rows = FormatSampleRows(rows);
  r.samples = rows.size();
  return out;
}

bool GenerateOptions::IsValid(std::string* error) const {
  std::ostringstream os;
  if (threads < 1) {
    os << "threads = " << threads << " must be >= 1";
  } else if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count) {
    os << "shard " << shard_index << "/" << shard_count << " must be i/N with 0 <= i < N";
  } else {
    return true;
  }
  if (error) *error = os.str();
  return false;
}

DatasetSummary GenerateDataset(const DatasetConfig& config, const dynamics::Robot& robot,
                               const GridExpansion& tasks, const std::string& out_dir,
                               const GenerateOptions& options) {
  const auto start_time = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw DatasetError(why);
  const int n = robot.model.nv();
  // The directory must hold this dataset or nothing.
  const DatasetIdentity identity = IdentityOf(config, robot, tasks);
  const PartialStore store(out_dir);
  const std::string meta_path = MetaFilePath(out_dir);
  if (!fs::exists(meta_path) && !store.HasManifest() && fs::exists(SamplesFilePath(out_dir))) {
    throw DatasetError("'" + out_dir +
                       "' holds a samples.csv with no meta.json beside it: ecotraj cannot show it "
                       "wrote it and does not overwrite it; move it away or choose another --out");
  }
  if (fs::exists(meta_path) && !store.HasManifest()) {
    DatasetMeta meta;
    try {
      meta = ReadMetaFile(meta_path);
    } catch (const std::exception&) {
      throw DatasetError("'" + out_dir + "' holds a meta.json that is not this dataset's");
    }
    if (meta.identity != identity) {
      throw DatasetError("'" + out_dir +
                         "' holds another dataset (different config, robot "
                         "files or grid); choose another --out or remove it");
    }
    DatasetSummary done;
    done.trajectories = meta.trajectories;
    done.samples = meta.samples;
    done.failed = meta.failed;
    done.complete = true;
    return done;  // already complete: nothing to do
  }
  store.Open(identity);

  // Resume: what is already finished.
  const int total = static_cast<int>(tasks.tasks.size());
  std::vector<Finished> finished(total);
  std::vector<char> have(total, 0);  // char, not bool: written by several threads
  std::vector<int> todo;
  std::vector<std::string> warnings;
  for (const GridTask& t : tasks.tasks) {
    std::string warning;
    Finished& f = finished[t.index];
    if (store.Read(t.index, n, &f.record, &f.rows, &warning)) {
      have[t.index] = 1;
    } else {
      if (!warning.empty()) warnings.push_back(warning);
      if (t.index % options.shard_count == options.shard_index) todo.push_back(t.index);
    }
  }
  for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());

  // Solve what is left, in parallel; each finished trajectory goes to the partial store.
  const MinEnergyOracle oracle(robot, config.oracle);
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  const int count = static_cast<int>(todo.size());
  ThreadFarm threads(options.threads);
  TaskFarm& farm = options.farm ? *options.farm : threads;
  farm.Run(
      todo, [&](int index) { return SolveDatasetTask(config, oracle, tasks.tasks[index]); },
      [&](Finished&& f) {
        const int index = f.record.traj;
        if (index < 0 || index >= total || have[index]) {
          throw DatasetError("task farm returned task " + std::to_string(index) +
                             ", which is not one left to solve");
        }
        store.Write(f.record, f.rows);
        finished[index] = std::move(f);
        have[index] = 1;  // distinct indices per call; read after Run returns
        const int d = ++done;
        if (options.progress) {
          std::lock_guard<std::mutex> lock(progress_mutex);
          options.progress(d, count);
        }
      });

  DatasetSummary summary;
  summary.computed = count;
  for (int k = 0; k < total; ++k) {
    if (!have[k]) continue;
    const TrajectoryRecord& r = finished[k].record;
    summary.trajectories += r.ok() ? 1 : 0;
    summary.failed += r.ok() ? 0 : 1;
    summary.samples += r.samples;
  }
  if (std::all_of(have.begin(), have.end(), [](char h) { return h != 0; })) {
    // Every task is finished: assemble the files, in task order.
    std::vector<TrajectoryRecord> records;
    std::string rows;
    for (Finished& f : finished) {
      records.push_back(std::move(f.record));
      rows += f.rows;
    }
    WriteSamplesFile(SamplesFilePath(out_dir), n, rows);
    WriteMetaFile(meta_path, config, robot, identity, tasks, records);
    store.Remove();
    summary.complete = true;
  }
  summary.wall_time_s = Seconds(start_time);
  return summary;
}

}  // namespace ecotraj::ocp
