// Oracle speed: one minimum-energy solve (Ceres, from the cubic prior) per iteration, cycling
// through 16 seeded random tasks inside the paper's training ranges (experiments/common/
// task_sampler.h), at the default resolution, on one thread. The SUNDIALS verification is not
// timed (OracleOptions::verify = false). The time is the whole MinEnergyOracle::Solve call
// (problem set-up, Ceres, the limits check and the adaptive energy quadratures of the prior and
// the optimum), and in the `_core` cases the solve alone (see BM_OracleSolve); counters: mean LM
// iterations, `ceres_ms` (OracleSolution::solve_time_s), `energy_ms`, `per_it_us` and the share of
// converged solves, and over the 16 tasks `task_p50_ms` and `task_p95_ms` (each task's median
// CPU time over its solves, then their median and nearest-rank p95). The `_kept` cases are the
// `_core` ones with one ocp::OracleWorkspace kept across the solves (the problem built once and
// re-targeted to each task); the others build it in every call.
//
// Joint limits (BM_OracleLimits): the same 16 UR5e tasks where the limits are active (seeded,
// each joint within +-0.6 rad of the training home, tf in [0.5, 0.9] s, kept when the
// unconstrained optimum exceeds a limit and the constrained solve converges), solved with
// OracleOptions::limits off (`unconstrained`) and on (`constrained`) in the same run; counters
// as above plus `outer` (augmented-Lagrangian outer iterations).
//
//   ./build/experiments/benchmarks/oracle_benchmark --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "ecotraj/experiments/common/active_limit_tasks.h"
#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace {

using namespace ecotraj;

// The 16 seeded benchmark tasks of a robot (TaskSampler seed 42; the regression test's too).
std::vector<ocp::Task> BenchmarkTasks(const dynamics::Robot& robot) {
  experiments::TaskSampler sampler(robot, 42);
  std::vector<ocp::Task> tasks;
  for (int k = 0; k < 16; ++k) tasks.push_back(sampler.Next());
  return tasks;
}

// This thread's CPU time, ms (a solve's time on a shared machine, as Google Benchmark's CPU
// column).
double ThreadCpuMs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

// `core`: the solve alone (OracleOptions::limits, solution_energy and prior_energy off: Ceres
// and the problem set-up); otherwise the whole default Solve call, with `energy_ms` (the two
// energy quadratures, OracleSolution::energy_time_s) and `ceres_ms` (the solve and the limits
// check, solve_time_s) apart. `per_it_us`: the mean time per LM iteration of the whole call
// minus the quadratures.
void BM_OracleSolve(benchmark::State& state, const char* name, bool core, bool kept) {
  const dynamics::Robot robot = dynamics::LoadRobot(name);
  const std::vector<ocp::Task> tasks = BenchmarkTasks(robot);
  ocp::OracleOptions options;
  options.verify = false;
  if (core) options.limits = options.solution_energy = options.prior_energy = false;
  const ocp::MinEnergyOracle oracle(robot, options);
  ocp::OracleWorkspace workspace;
  size_t k = 0;
  double iterations = 0, converged = 0, solves = 0, ceres_s = 0, energy_s = 0;
  std::vector<std::vector<double>> task_ms(tasks.size());  // every solve's CPU time, per task
  for (auto& t : task_ms) t.reserve(1 << 14);
  for (auto _ : state) {
    const size_t task = k++ % tasks.size();
    const double start = ThreadCpuMs();
    const ocp::OracleSolution s = oracle.Solve(tasks[task], kept ? &workspace : nullptr);
    task_ms[task].push_back(ThreadCpuMs() - start);
    iterations += s.iterations;
    ceres_s += s.solve_time_s;
    energy_s += s.energy_time_s;
    converged += s.converged() ? 1 : 0;
    solves += 1;
    benchmark::DoNotOptimize(s.final_cost);
  }
  state.counters["iterations"] = iterations / solves;
  state.counters["ceres_ms"] = 1e3 * ceres_s / solves;
  state.counters["energy_ms"] = 1e3 * energy_s / solves;
  state.counters["per_it_us"] = 1e6 * ceres_s / std::max(1.0, iterations);
  state.counters["converged"] = converged / solves;
  // Over the tasks: each task's median CPU time, then their median and p95 (nearest rank).
  std::vector<double> medians;
  for (std::vector<double>& t : task_ms) {
    if (t.empty()) continue;
    std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
    medians.push_back(t[t.size() / 2]);
  }
  if (!medians.empty()) {
    std::sort(medians.begin(), medians.end());
    const size_t rank95 = static_cast<size_t>(std::ceil(0.95 * medians.size())) - 1;
    state.counters["task_p50_ms"] = medians[medians.size() / 2];
    state.counters["task_p95_ms"] = medians[rank95];
  }
  state.SetLabel(std::string(name) + (kept   ? ", solve only, kept workspace"
                                      : core ? ", solve only"
                                             : ", whole call"));
}

// The optima of the benchmark's tasks (tests/ocp/oracle_regression_test.cc holds them to the
// first release's energies within 1e-6): the mean energy over the 16 tasks as a counter.
void BM_OracleEnergies(benchmark::State& state, const char* name) {
  const dynamics::Robot robot = dynamics::LoadRobot(name);
  const std::vector<ocp::Task> tasks = BenchmarkTasks(robot);
  ocp::OracleOptions options;
  options.verify = false;
  const ocp::MinEnergyOracle oracle(robot, options);
  double mean = 0;
  for (auto _ : state) {
    mean = 0;
    for (const ocp::Task& t : tasks) mean += oracle.Solve(t).energy.energy_j / tasks.size();
  }
  state.counters["mean_energy_j"] = mean;
  state.SetLabel(name);
}

// All 16 tasks of BM_OracleSolve's `_kept` case in one iteration, in order: a fixed amount of
// work for instruction counts (valgrind --tool=callgrind) of one change against another.
// Counters: LM iterations over the 16 solves and their mean final cost.
void BM_OracleTasks(benchmark::State& state, const char* name) {
  const dynamics::Robot robot = dynamics::LoadRobot(name);
  const std::vector<ocp::Task> tasks = BenchmarkTasks(robot);
  ocp::OracleOptions options;
  options.verify = false;
  options.limits = options.solution_energy = options.prior_energy = false;
  const ocp::MinEnergyOracle oracle(robot, options);
  ocp::OracleWorkspace workspace;
  double iterations = 0, cost = 0;
  for (auto _ : state) {
    iterations = cost = 0;
    for (const ocp::Task& t : tasks) {
      const ocp::OracleSolution s = oracle.Solve(t, &workspace);
      iterations += s.iterations;
      cost += s.final_cost / tasks.size();
    }
  }
  state.counters["iterations"] = iterations;
  state.counters["mean_cost"] = cost;
  state.SetLabel(std::string(name) + ", 16 tasks, kept workspace");
}

// The UR5e tasks with active limits (see the file comment), chosen once per process.
const std::vector<ocp::Task>& ActiveLimitTasks(const dynamics::Robot& robot) {
  static const std::vector<ocp::Task> tasks = experiments::DrawActiveLimitTasks(robot, 16);
  return tasks;
}

void BM_OracleLimits(benchmark::State& state, bool limits) {
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  const std::vector<ocp::Task>& tasks = ActiveLimitTasks(robot);
  ocp::OracleOptions options;
  options.verify = false;
  options.limits = limits;
  const ocp::MinEnergyOracle oracle(robot, options);
  size_t k = 0;
  double iterations = 0, outer = 0, converged = 0, solves = 0, ceres_s = 0;
  for (auto _ : state) {
    const ocp::OracleSolution s = oracle.Solve(tasks[k++ % tasks.size()]);
    iterations += s.iterations;
    outer += s.outer_iterations;
    ceres_s += s.solve_time_s;
    converged += s.converged() ? 1 : 0;
    solves += 1;
    benchmark::DoNotOptimize(s.final_cost);
  }
  state.counters["iterations"] = iterations / solves;
  state.counters["outer"] = outer / solves;
  state.counters["ceres_ms"] = 1e3 * ceres_s / solves;
  state.counters["converged"] = converged / solves;
  state.SetLabel(limits ? "ur5e, limits on" : "ur5e, limits off");
}

BENCHMARK_CAPTURE(BM_OracleSolve, pendulum, "pendulum", false, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, scara, "scara", false, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, ur5e, "ur5e", false, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, pendulum_core, "pendulum", true, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, scara_core, "scara", true, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, ur5e_core, "ur5e", true, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, pendulum_kept, "pendulum", true, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, scara_kept, "scara", true, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, ur5e_kept, "ur5e", true, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleTasks, pendulum, "pendulum")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleTasks, scara, "scara")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleTasks, ur5e, "ur5e")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleEnergies, ur5e, "ur5e")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_OracleLimits, ur5e_active_unconstrained, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleLimits, ur5e_active_constrained, true)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
