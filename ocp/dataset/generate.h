// Generating a dataset: every task of a grid or an evaluation set is solved by the oracle
// (ocp/min_energy_problem.h) and re-simulated by the verifier; a task that does not converge,
// fails its verification or ends further than max_terminal_position_error from qf is recorded
// as failed and has no rows. Each successful trajectory is sampled at the config's rate
// (sampling.h). Output in DIR: samples.csv (samples_file.h) and meta.json (meta_file.h), in task
// order and byte-identical for any number of threads.
//
// Each finished trajectory goes to DIR's partial store (partial_store.h) first, so a run that is
// killed continues where it stopped. A shard i/N computes only the tasks with index % N == i;
// samples.csv and meta.json are written once every task is finished, in one directory or after
// merging shard directories into one (merge.h). A directory holding another dataset is refused,
// never overwritten.
//
// Where the tasks are solved is a TaskFarm: this process's threads by default, or the ranks of
// an MPI job (ocp/dataset/mpi/mpi_generate.h); the files are the same either way.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/grid.h"
#include "ecotraj/ocp/dataset/meta_file.h"

namespace ecotraj::ocp {

class MinEnergyOracle;

/// A finished task: its record and, when it succeeded, its rows (FormatSampleRows).
struct FinishedTrajectory {
  TrajectoryRecord record;
  std::string rows;
};

/// Solves one task of a dataset: the oracle, the verification, the terminal-error check and the
/// sampling. Never throws for a task the oracle refuses or fails (the record says why); throws
/// only for what is not the task's fault (e.g. std::bad_alloc).
FinishedTrajectory SolveDatasetTask(const DatasetConfig& config, const MinEnergyOracle& oracle,
                                    const GridTask& task);

/// Where the tasks left to solve are solved.
class TaskFarm {
 public:
  virtual ~TaskFarm() = default;
  /// Solves the tasks `todo` (indices into the expansion's tasks): for each, obtains its result,
  /// locally through `solve_here` (thread-safe) or elsewhere, and passes it to `finished`
  /// (thread-safe; it stores the trajectory), once per task. When a task cannot be finished
  /// (an exception, a failed worker), throws once the work under way has stopped; what was
  /// passed to `finished` before is kept.
  virtual void Run(const std::vector<int>& todo,
                   const std::function<FinishedTrajectory(int)>& solve_here,
                   const std::function<void(FinishedTrajectory&&)>& finished) = 0;
};

struct GenerateOptions {
  int threads = 1;      ///< oracle solves in parallel; >= 1
  int shard_index = 0;  ///< compute only tasks with index % shard_count == shard_index
  int shard_count = 1;  ///< >= 1, and 0 <= shard_index < shard_count
  /// Called after every finished trajectory with (done, total) of this run's share, from one
  /// thread at a time.
  std::function<void(int, int)> progress;
  /// Where the tasks are solved; nullptr: `threads` threads of this process. Not owned.
  TaskFarm* farm = nullptr;

  /// Checks threads and the shard. On failure returns false and writes the problem.
  bool IsValid(std::string* error) const;
};

struct DatasetSummary {
  int trajectories = 0;   ///< successful (with rows)
  int samples = 0;        ///< rows
  int failed = 0;         ///< tasks recorded as failed
  int computed = 0;       ///< solved in this run (the rest were resumed or are another shard's)
  bool complete = false;  ///< samples.csv and meta.json are written
  double wall_time_s = 0.0;
};

/// Generates the dataset of `tasks` (ExpandGrid or DrawEvaluationSet of `config`) into
/// `out_dir`. A directory already holding this dataset's files is left as it is (summary from
/// its meta.json, computed = 0). Throws DatasetError for invalid options, an unusable
/// directory, or a directory holding another dataset or a partial run of one.
DatasetSummary GenerateDataset(const DatasetConfig& config, const dynamics::Robot& robot,
                               const GridExpansion& tasks, const std::string& out_dir,
                               const GenerateOptions& options);

}  // namespace ecotraj::ocp
