// Planner speed against the oracle, in one run: Planner::Plan (candidates, energy scores, the
// uncertainty, the best candidate sampled at the dataset's output rate) on 16 seeded random tasks
// inside the paper's training ranges, per robot and regressor at the paper's sizes (NN ensemble
// 10 x (50-50) for the pendulum and SCARA, 6 x (100-100) for the UR5e; GP with 100 inducing
// points and 10 samples). Plan time does not depend on the weights' values, so the networks keep
// their seeded initial weights and the GPs are fitted to a small synthetic set (no
// hyperparameter iterations); BM_Oracle solves the same tasks (verify off).
//
//   ./build/experiments/benchmarks/planner_benchmark --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <map>

#include "ecotraj/experiments/benchmarks/benchmark_models.h"
#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace {

using namespace ecotraj;
using benchmarks::MakeSetup;
using benchmarks::Setup;

const Setup& Get(const char* name) {
  static std::map<std::string, Setup>* setups = new std::map<std::string, Setup>;
  auto it = setups->find(name);
  if (it == setups->end()) it = setups->emplace(name, MakeSetup(name)).first;
  return it->second;
}

void BM_Plan(benchmark::State& state, const char* name, bool gp, bool float32 = false) {
  const Setup& s = Get(name);
  learning::PlannerOptions o;
  o.samples = 10;
  o.float32 = float32;
  o.output_rate_hz = s.rate_hz;
  o.max_duration_s = 4.0;
  const learning::Planner planner = gp ? learning::Planner(s.robot.model, s.gp, o)
                                       : learning::Planner(s.robot.model, s.ensemble, o);
  learning::PlannerWorkspace ws(planner);
  size_t k = 0;
  for (auto _ : state) {
    const learning::PlanStatus st = planner.Plan(s.tasks[k++ % s.tasks.size()], &ws);
    benchmark::DoNotOptimize(st);
    if (st != learning::PlanStatus::kOk) state.SkipWithError("plan failed");
  }
  state.counters["candidates"] = planner.num_candidates();
  state.SetLabel(std::string(name) + (gp ? " GP" : float32 ? " NN float32" : " NN"));
}

void BM_Oracle(benchmark::State& state, const char* name) {
  const Setup& s = Get(name);
  ocp::OracleOptions options;
  options.verify = false;
  const ocp::MinEnergyOracle oracle(s.robot, options);
  size_t k = 0;
  for (auto _ : state) {
    const ocp::OracleSolution sol = oracle.Solve(s.tasks[k++ % s.tasks.size()]);
    benchmark::DoNotOptimize(sol.final_cost);
  }
  state.SetLabel(name);
}

}  // namespace

BENCHMARK_CAPTURE(BM_Plan, pendulum_nn, "pendulum", false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, pendulum_gp, "pendulum", true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Oracle, pendulum, "pendulum")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, scara_nn, "scara", false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, scara_gp, "scara", true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Oracle, scara, "scara")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, ur5e_nn, "ur5e", false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, ur5e_nn_float32, "ur5e", false, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, pendulum_nn_float32, "pendulum", false, true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, ur5e_gp, "ur5e", true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Oracle, ur5e, "ur5e")->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
