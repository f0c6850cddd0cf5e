// Oracle speed: one minimum-energy solve (Ceres, from the cubic prior) per iteration, cycling
// through 16 seeded random tasks inside the paper's training ranges (experiments/common/
// task_sampler.h), at the default resolution, on one thread. The SUNDIALS verification is not
// timed (OracleOptions::verify = false). The time is the whole MinEnergyOracle::Solve call
// (problem set-up, Ceres, and the adaptive energy quadrature of the prior and the optimum);
// counters: `ceres_ms` (Ceres' own solve time, OracleSolution::solve_time_s), mean LM iterations
// and the share of converged solves.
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

#include <random>
#include <vector>

#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace {

using namespace ecotraj;

void BM_OracleSolve(benchmark::State& state, const char* name) {
  const dynamics::Robot robot = dynamics::LoadRobot(name);
  experiments::TaskSampler sampler(robot, 42);
  std::vector<ocp::Task> tasks;
  for (int k = 0; k < 16; ++k) tasks.push_back(sampler.Next());
  ocp::OracleOptions options;
  options.verify = false;
  const ocp::MinEnergyOracle oracle(robot, options);
  size_t k = 0;
  double iterations = 0, converged = 0, solves = 0, ceres_s = 0;
  for (auto _ : state) {
    const ocp::OracleSolution s = oracle.Solve(tasks[k++ % tasks.size()]);
    iterations += s.iterations;
    ceres_s += s.solve_time_s;
    converged += s.converged() ? 1 : 0;
    solves += 1;
    benchmark::DoNotOptimize(s.final_cost);
  }
  state.counters["iterations"] = iterations / solves;
  state.counters["ceres_ms"] = 1e3 * ceres_s / solves;
  state.counters["converged"] = converged / solves;
  state.SetLabel(name);
}

// The UR5e tasks with active limits (see the file comment), chosen once per process.
const std::vector<ocp::Task>& ActiveLimitTasks(const dynamics::Robot& robot) {
  static const std::vector<ocp::Task> tasks = [&] {
    std::mt19937 rng(7);
    auto uniform = [&](double lo, double hi) {
      return std::uniform_real_distribution<double>(lo, hi)(rng);
    };
    static const double home[6] = {0.0, -1.57, 1.57, -1.57, -1.57, 0.0};
    ocp::OracleOptions off, on;
    off.verify = on.verify = false;
    off.limits = false;
    const ocp::MinEnergyOracle free(robot, off), limited(robot, on);
    std::vector<ocp::Task> kept;
    while (kept.size() < 16) {
      ocp::Task task{Eigen::VectorXd(6), Eigen::VectorXd(6), uniform(0.5, 0.9)};
      for (int i = 0; i < 6; ++i) {
        task.q0(i) = home[i] + uniform(-0.6, 0.6);
        task.qf(i) = home[i] + uniform(-0.6, 0.6);
      }
      const ocp::OracleSolution u = free.Solve(task);
      if (!u.converged() || ocp::CheckLimits(robot.model, *u.trajectory).feasible) continue;
      if (limited.Solve(task).converged()) kept.push_back(task);
    }
    return kept;
  }();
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

BENCHMARK_CAPTURE(BM_OracleSolve, pendulum, "pendulum")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, scara, "scara")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, ur5e, "ur5e")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleLimits, ur5e_active_unconstrained, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleLimits, ur5e_active_constrained, true)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
