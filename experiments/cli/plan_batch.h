// `ecotraj plan --tasks FILE --out-dir D`: many tasks planned by one shared Planner, one
// PlannerWorkspace per thread (internal to experiments/cli).
//
// The tasks file (CSV): a header line, then one task per line,
//   q0_1,...,q0_n,qf_1,...,qf_n,tf
// (n the robot's joints; start and goal in rad, duration in s). Lines may end in "\r\n"; spaces
// around a value are ignored. A file that is empty or has no task, a header other than that, a
// line with another number of values, a value that is not a finite number, more than kMaxTasks
// tasks or more than kMaxTasksFileBytes bytes is refused with InputError naming FILE:LINE. A task
// the planner refuses (tf <= 0, a joint outside its limits) is not an error of the file: its
// line of plans.jsonl says "invalid_task" and why.
//
// The output: D/plans.jsonl, one JSON object per task in the file's order,
//   {"task": i, <the plan fields of `plan --json`: PlanJson below, without plan_time_s>}
//   {"task": i, "status": "invalid_task" | "numerical_failure", "message": "..."}
// byte-identical for any number of threads, written atomically after every task is planned;
// with trajectories, D/traj_NNNNNN.csv (NNNNNN = i, 6 digits or more) for each task with a
// trajectory, in the CSV of `plan --out`. An existing D/plans.jsonl or D/traj_NNNNNN.csv is
// replaced only when it is a regular file in the form this command writes; anything else there
// (a directory, a link, a device, a file of other content) is refused before planning.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/ocp/limits.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::cli {

/// What a plan returns: the plan itself, or its refined trajectory (`plan --refine`).
struct ReturnedPlan {
  std::string status;  ///< "ok" or "limits_violated"
  double energy_j = 0.0, prior_energy_j = 0.0;
  /// The limit check of the returned trajectory; nullptr when limits are not checked.
  const ocp::LimitsReport* limits = nullptr;
};

/// The fields of `plan --json` that describe one plan (r, the last plan on a workspace of
/// `planner`), in this order: status, energy_j, prior_energy_j, saving (from returned's
/// energies), uncertainty, plan_time_s (only with `with_time`), best, candidate_energy_j,
/// unpolished_energy_j,
/// candidates [{name, energy_j}], boundary_error, limits (when returned.limits is set).
nlohmann::ordered_json PlanJson(const learning::Planner& planner, const learning::PlanResult& r,
                                const ReturnedPlan& returned, bool with_time);

/// Bounds of a tasks file, checked before anything is allocated from it.
constexpr long kMaxTasks = 1000000;
constexpr long long kMaxTasksFileBytes = 1LL << 30;

/// "q0_1,...,q0_n,qf_1,...,qf_n,tf".
std::string TasksHeader(int joints);

/// The tasks of the file at `path` for a robot of `joints` joints (see above), at most
/// `max_tasks` of them in at most `max_bytes` bytes; throws InputError.
std::vector<ocp::Task> ReadTasksFile(const std::string& path, int joints,
                                     long max_tasks = kMaxTasks,
                                     long long max_bytes = kMaxTasksFileBytes);

/// A tasks file of `tasks` (all of one joint count, at least one), full double precision.
std::string TasksCsv(const std::vector<ocp::Task>& tasks);

/// "traj_000012.csv".
std::string TrajectoryFileName(int task);

struct BatchOptions {
  int threads = 1;
  bool limits = true;  ///< check each plan against the robot's limits (CheckPlanLimits)
  /// When not empty, each task's returned trajectory is written to this folder
  /// (TrajectoryFileName) at `rate_hz`.
  std::string trajectory_dir;
  double rate_hz = 100.0;
};

/// Plan statuses as written to plans.jsonl, in the order of the summary's counts.
inline const std::array<const char*, 4> kBatchStatuses = {"ok", "limits_violated", "invalid_task",
                                                          "numerical_failure"};

struct BatchResult {
  std::vector<std::string> lines;    ///< per task: its JSON line, without the newline
  std::array<long, 4> counts{};      ///< tasks per kBatchStatuses entry
  long long_way_round = 0;           ///< tasks with a goal the long way round (ShorterGoalWarning)
  std::string first_long_way_round;  ///< the warning of the first of them
  double wall_time_s = 0.0;          ///< of the planning loop
  /// CPU time of the planning loop, summed over its threads (what the plans cost on a machine
  /// shared with other work, where the wall time also counts waiting for a core).
  double cpu_time_s = 0.0;
  /// Summed over the tasks (thread time): Planner::Plan, CheckPlanLimits, and writing the
  /// trajectory files.
  double plan_time_s = 0.0, limits_time_s = 0.0, trajectory_time_s = 0.0;
};

/// Throws InputError when `dir` or an output file in it that this batch would replace is not
/// what PlanTasks writes (see above). `tasks` and `trajectories` as for PlanTasks.
void CheckBatchOutput(const std::string& dir, int tasks, bool trajectories);

/// Plans every task on options.threads threads (one workspace each) for `robot` (the planner's
/// robot). Writes the trajectory files when asked (and removes a trajectory file of this
/// command's form left for a task that has none now); the lines are the caller's to write.
BatchResult PlanTasks(const learning::Planner& planner, const dynamics::Robot& robot,
                      const std::vector<ocp::Task>& tasks, const BatchOptions& options);

}  // namespace ecotraj::cli
