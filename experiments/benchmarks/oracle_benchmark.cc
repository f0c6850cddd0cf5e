// Oracle speed: one minimum-energy solve (Ceres, from the cubic prior) per iteration, cycling
// through 16 seeded random tasks inside the paper's training ranges (experiments/common/
// task_sampler.h), at the default resolution, on one thread. The SUNDIALS verification is not
// timed (OracleOptions::verify = false). The time is the whole MinEnergyOracle::Solve call
// (problem set-up, Ceres, and the adaptive energy quadrature of the prior and the optimum);
// counters: `ceres_ms` (Ceres' own solve time, OracleSolution::solve_time_s), mean LM iterations
// and the share of converged solves.
//
//   ./build/experiments/benchmarks/oracle_benchmark --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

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

BENCHMARK_CAPTURE(BM_OracleSolve, pendulum, "pendulum")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, scara, "scara")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OracleSolve, ur5e, "ur5e")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
