#include "ecotraj/experiments/cli/plan_batch.h"

#include <sys/stat.h>
#include <time.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/base/parallel_for.h"
#include "ecotraj/experiments/cli/limits_json.h"
#include "ecotraj/experiments/cli/parse.h"
#include "ecotraj/experiments/cli/trajectory_csv.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/learning/planner/plan_limits.h"

namespace ecotraj::cli {
namespace {

namespace fs = std::filesystem;

std::string Trim(const std::string& s) {
  const size_t begin = s.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  const size_t end = s.find_last_not_of(" \t");
  return s.substr(begin, end - begin + 1);
}

std::vector<std::string> SplitCommas(const std::string& line) {
  std::vector<std::string> cells;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    cells.push_back(Trim(line.substr(start, comma == std::string::npos ? comma : comma - start)));
    if (comma == std::string::npos) return cells;
    start = comma + 1;
  }
}

// The value of one cell; `where` is "FILE:LINE".
double ParseCell(const std::string& cell, const std::string& where, const std::string& column) {
  const auto fail = [&](const std::string& why) {
    throw InputError(where + ": " + column + " = '" + cell + "' " + why);
  };
  if (cell.empty()) fail("is not a number");
  const char* begin = cell.c_str();
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(begin, &end);
  if (end == begin || *end != '\0') fail("is not a number");
  if (errno == ERANGE && std::isfinite(x)) {
    fail("is too small to be represented as a double (underflow)");
  }
  if (!std::isfinite(x) || errno == ERANGE) fail("is not finite");
  return x;
}

std::vector<std::string> HeaderNames(int joints) {
  std::vector<std::string> names;
  for (const char* prefix : {"q0_", "qf_"}) {
    for (int i = 1; i <= joints; ++i) names.push_back(prefix + std::to_string(i));
  }
  names.push_back("tf");
  return names;
}

// What PlanTasks writes: plans.jsonl begins with task 0's line, a trajectory file with the CSV
// header, after a note line "# ..." when there is one.
bool LooksWritten(const fs::path& path, bool plans) {
  std::ifstream in(path, std::ios::binary);
  std::string first;
  if (!std::getline(in, first)) return false;
  if (plans) return first.rfind("{\"task\":0,\"status\":\"", 0) == 0;
  if (first.rfind("# ", 0) == 0 && !std::getline(in, first)) return false;
  return first.rfind("t,q_1,", 0) == 0;
}

void CheckReplaceable(const fs::path& path, bool plans) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(path, ec);
  if (!fs::exists(st)) return;
  const std::string p = path.string();
  if (fs::is_symlink(st)) {
    throw InputError("'" + p + "' is a symbolic link, which ecotraj plan did not write; it is " +
                     "not replaced (remove it, or choose another --out-dir)");
  }
  if (!fs::is_regular_file(st)) {
    throw InputError("'" + p + "' is not a regular file; it is not replaced (choose another " +
                     "--out-dir)");
  }
  if (!LooksWritten(path, plans)) {
    throw InputError("'" + p + "' is not " + (plans ? "a plans.jsonl" : "a trajectory file") +
                     " of ecotraj plan --tasks, so it is not replaced (remove it, or choose " +
                     "another --out-dir)");
  }
}

// 0..3: the index of the status in kBatchStatuses.
int StatusIndex(learning::PlanStatus status) {
  switch (status) {
    case learning::PlanStatus::kOk:
      return 0;
    case learning::PlanStatus::kLimitsViolated:
      return 1;
    case learning::PlanStatus::kInvalidTask:
      return 2;
    case learning::PlanStatus::kNumericalFailure:
      return 3;
    case learning::PlanStatus::kWrongWorkspace:
      break;
  }
  throw std::logic_error("a plan on a workspace of another planner");
}

// CPU time of the calling thread, s.
double ThreadCpuSeconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

nlohmann::ordered_json PlanJson(const learning::Planner& planner, const learning::PlanResult& r,
                                const ReturnedPlan& returned, bool with_time) {
  nlohmann::ordered_json j;
  j["status"] = returned.status;
  j["energy_j"] = returned.energy_j;
  j["prior_energy_j"] = returned.prior_energy_j;
  j["saving"] = (returned.prior_energy_j - returned.energy_j) / std::abs(returned.prior_energy_j);
  j["uncertainty"] = r.uncertainty;
  if (with_time) j["plan_time_s"] = r.plan_time_s;
  j["best"] = planner.ReturnedName(r);
  j["candidate_energy_j"] = r.candidate_energy_j;
  j["unpolished_energy_j"] = r.unpolished_energy_j;
  nlohmann::ordered_json candidates = nlohmann::ordered_json::array();
  for (int c = 0; c < planner.num_candidates(); ++c) {
    candidates.push_back({{"name", planner.CandidateName(c)}, {"energy_j", r.energies(c)}});
  }
  j["candidates"] = candidates;
  j["boundary_error"] = r.boundary_error;
  if (returned.limits) j["limits"] = LimitsJson(*returned.limits);
  return j;
}

std::string TasksHeader(int joints) {
  std::string header;
  for (const std::string& name : HeaderNames(joints)) header += (header.empty() ? "" : ",") + name;
  return header;
}

std::vector<ocp::Task> ReadTasksFile(const std::string& path, int joints, long max_tasks,
                                     long long max_bytes) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) throw InputError("tasks file '" + path + "' does not exist");
  if (!fs::is_regular_file(st)) throw InputError("tasks file '" + path + "' is not a file");
  const auto bytes = fs::file_size(path, ec);
  if (ec) throw InputError("cannot read tasks file '" + path + "': " + ec.message());
  if (bytes > static_cast<std::uintmax_t>(max_bytes)) {
    throw InputError("tasks file '" + path + "' has " + std::to_string(bytes) +
                     " bytes, more than the " + std::to_string(max_bytes) + " accepted");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open tasks file '" + path + "'");
  const std::vector<std::string> names = HeaderNames(joints);
  const std::string header = TasksHeader(joints);
  const size_t columns = names.size();
  std::string line;
  if (!std::getline(in, line)) {
    throw InputError(path + " is empty: a header line " + header + " is expected");
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> got = SplitCommas(line);
  if (got != names) {
    throw InputError(path + ":1: the header is '" + line + "'; a task of a robot of " +
                     std::to_string(joints) + (joints == 1 ? " joint" : " joints") +
                     " has the header " + header);
  }
  std::vector<ocp::Task> tasks;
  long number = 1;
  while (std::getline(in, line)) {
    ++number;
    const std::string where = path + ":" + std::to_string(number);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (Trim(line).empty()) throw InputError(where + " is empty");
    if (static_cast<long>(tasks.size()) >= max_tasks) {
      throw InputError(where + ": more than " + std::to_string(max_tasks) +
                       " tasks (the most a tasks file may have)");
    }
    const std::vector<std::string> cells = SplitCommas(line);
    if (cells.size() != columns) {
      throw InputError(where + " has " + std::to_string(cells.size()) +
                       (cells.size() == 1 ? " value" : " values") + ", the header " +
                       std::to_string(columns) + " columns");
    }
    ocp::Task task{Eigen::VectorXd(joints), Eigen::VectorXd(joints), 0.0};
    for (int i = 0; i < joints; ++i) {
      task.q0(i) = ParseCell(cells[i], where, names[i]);
      task.qf(i) = ParseCell(cells[joints + i], where, names[joints + i]);
    }
    task.tf = ParseCell(cells[2 * joints], where, "tf");
    tasks.push_back(std::move(task));
  }
  if (in.bad()) throw InputError("cannot read tasks file '" + path + "'");
  if (tasks.empty()) throw InputError(path + " has no tasks, only the header");
  return tasks;
}

std::string TasksCsv(const std::vector<ocp::Task>& tasks) {
  std::ostringstream os;
  os.precision(17);
  os << TasksHeader(tasks.empty() ? 0 : static_cast<int>(tasks.front().q0.size())) << "\n";
  for (const ocp::Task& task : tasks) {
    for (const Eigen::VectorXd* q : {&task.q0, &task.qf}) {
      for (Eigen::Index i = 0; i < q->size(); ++i) os << (*q)(i) << ",";
    }
    os << task.tf << "\n";
  }
  return os.str();
}

std::string TrajectoryFileName(int task) {
  char name[32];
  std::snprintf(name, sizeof name, "traj_%06d.csv", task);
  return name;
}

void CheckBatchOutput(const std::string& dir, int tasks, bool trajectories) {
  std::error_code ec;
  const fs::file_status st = fs::status(dir, ec);
  if (fs::exists(st) && !fs::is_directory(st)) {
    throw InputError("--out-dir '" + dir + "' is not a directory");
  }
  if (!fs::exists(st)) return;
  CheckReplaceable(fs::path(dir) / "plans.jsonl", true);
  if (!trajectories) return;
  for (int i = 0; i < tasks; ++i) CheckReplaceable(fs::path(dir) / TrajectoryFileName(i), false);
}

BatchResult PlanTasks(const learning::Planner& planner, const dynamics::Robot& robot,
                      const std::vector<ocp::Task>& tasks, const BatchOptions& options) {
  const int count = static_cast<int>(tasks.size());
  const int threads = std::max(1, std::min(options.threads, count));
  struct Totals {
    std::array<long, 4> counts{};
    long long_way_round = 0;
    int first_long_way_round = std::numeric_limits<int>::max();
    std::string first_warning;
    double plan_time_s = 0.0, limits_time_s = 0.0, trajectory_time_s = 0.0, cpu_time_s = 0.0;
  };
  std::vector<std::unique_ptr<learning::PlannerWorkspace>> workspaces;
  for (int t = 0; t < threads; ++t) {
    workspaces.push_back(std::make_unique<learning::PlannerWorkspace>(planner));
  }
  std::vector<Totals> totals(threads);
  BatchResult result;
  result.lines.resize(count);
  const bool limits = options.limits && ocp::HasLimits(robot.model);
  const bool trajectories = !options.trajectory_dir.empty();
  std::atomic<int> next{0};
  const auto start = std::chrono::steady_clock::now();
  ParallelFor(threads, threads, [&](int t) {
    learning::PlannerWorkspace& ws = *workspaces[t];
    Totals& total = totals[t];
    const double cpu_start = ThreadCpuSeconds();
    for (int i = next++; i < count; i = next++) {
      const ocp::Task& task = tasks[i];
      learning::PlanStatus status = planner.Plan(task, &ws);
      const learning::PlanResult& r = ws.result;
      nlohmann::ordered_json j;
      j["task"] = i;
      if (!learning::HoldsPlan(status)) {
        const int s = StatusIndex(status);
        ++total.counts[s];
        j["status"] = kBatchStatuses[s];
        j["message"] = status == learning::PlanStatus::kInvalidTask
                           ? planner.DescribeInvalidTask(task)
                           : std::string("a non-finite prediction or energy");
      } else {
        total.plan_time_s += r.plan_time_s;
        if (limits) {
          const auto check = std::chrono::steady_clock::now();
          status = learning::CheckPlanLimits(planner, &ws);
          total.limits_time_s += Seconds(check);
        }
        const int s = StatusIndex(status);
        ++total.counts[s];
        j.update(PlanJson(
            planner, r,
            {kBatchStatuses[s], r.energy_j, r.prior_energy_j, limits ? &r.limits : nullptr},
            false));
        if (const std::string w = ocp::ShorterGoalWarning(robot.model, task); !w.empty()) {
          if (total.long_way_round++ == 0) {
            total.first_long_way_round = i;
            total.first_warning = w.rfind("warning: ", 0) == 0 ? w.substr(9) : w;
          }
        }
      }
      if (trajectories) {
        const auto write = std::chrono::steady_clock::now();
        const std::string path =
            (fs::path(options.trajectory_dir) / TrajectoryFileName(i)).string();
        if (learning::HoldsPlan(status)) {
          const std::unique_ptr<ocp::Trajectory> returned =
              learning::CandidateTrajectory(planner, &ws, r.returned);
          const std::string note = status == learning::PlanStatus::kLimitsViolated
                                       ? "limits exceeded: " + LimitsLine(r.limits)
                                       : std::string();
          WriteFileAtomically(path, TrajectoryCsv(robot.model, *returned, options.rate_hz, note));
        } else {
          std::error_code ec;
          fs::remove(path, ec);  // an earlier run's (CheckBatchOutput checked its form)
        }
        total.trajectory_time_s += Seconds(write);
      }
      result.lines[i] = j.dump();
    }
    total.cpu_time_s += ThreadCpuSeconds() - cpu_start;
  });
  result.wall_time_s = Seconds(start);
  int first = std::numeric_limits<int>::max();
  for (const Totals& total : totals) {
    for (size_t s = 0; s < total.counts.size(); ++s) result.counts[s] += total.counts[s];
    result.long_way_round += total.long_way_round;
    if (total.long_way_round > 0 && total.first_long_way_round < first) {
      first = total.first_long_way_round;
      result.first_long_way_round = "task " + std::to_string(first) + ": " + total.first_warning;
    }
    result.plan_time_s += total.plan_time_s;
    result.limits_time_s += total.limits_time_s;
    result.trajectory_time_s += total.trajectory_time_s;
    result.cpu_time_s += total.cpu_time_s;
  }
  return result;
}

}  // namespace ecotraj::cli
