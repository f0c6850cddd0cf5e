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

#include <algorithm>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "ecotraj/experiments/benchmarks/benchmark_models.h"
#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/learning/planner/refine.h"
#include "ecotraj/ocp/energy.h"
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

// The planner's variants: its defaults; double network layers; the 2026-12-21 planner (double
// layers, two polish steps that each form the Gauss-Newton model anew) for a before/after.
enum class Variant { kDefaults, kFloat64, kDoubleTwoFullSteps };

void BM_Plan(benchmark::State& state, const char* name, bool gp,
             Variant variant = Variant::kDefaults) {
  const Setup& s = Get(name);
  learning::PlannerOptions o;
  o.samples = 10;
  if (variant != Variant::kDefaults) o.float32 = false;
  if (variant == Variant::kDoubleTwoFullSteps) {
    o.polish_iterations = 2;
    o.polish_relinearize = true;
  }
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
  const char* suffix = variant == Variant::kFloat64              ? " float64"
                       : variant == Variant::kDoubleTwoFullSteps ? " before (2 full steps, float64)"
                                                                 : "";
  state.SetLabel(std::string(name) + (gp ? " GP" : " NN") + suffix);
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

// Refine (learning/planner/refine.h, its default budget of 10 iterations, verify off) from the
// NN plan of each task; the time is the Refine call alone, without the energy quadratures (the
// refined trajectory's energy is computed after it, untimed, as reproduce's refine table does). The
// networks keep their seeded initial weights (see the file comment), so the plan is a poorer start
// than a trained planner's. Counters: mean LM iterations, and `ocp_share` = mean refined saving /
// mean OCP saving over the 16 tasks (both against the prior's energy; the OCP solved once
// beforehand). The workspace keeps the oracle's problem between refines (PlannerWorkspace::refine);
// the
// `_fresh` cases drop it before each refine, as a first refine on a new workspace pays.
void BM_Refine(benchmark::State& state, const char* name, bool kept = true) {
  const Setup& s = Get(name);
  learning::PlannerOptions o;
  o.samples = 10;
  o.output_rate_hz = s.rate_hz;
  o.max_duration_s = 4.0;
  const learning::Planner planner(s.robot.model, s.ensemble, o);
  learning::PlannerWorkspace ws(planner);
  ocp::OracleOptions oo;
  oo.verify = false;
  const ocp::MinEnergyOracle oracle(s.robot, oo);
  std::vector<double> prior, optimum;
  for (const ocp::Task& t : s.tasks) {
    const ocp::OracleSolution opt = oracle.Solve(t);
    prior.push_back(opt.prior_energy.energy_j);
    optimum.push_back(opt.energy.energy_j);
  }
  learning::RefineOptions ro;
  ro.oracle.verify = false;
  ro.oracle.prior_energy = ro.oracle.solution_energy = false;
  size_t k = 0;
  double iterations = 0, solves = 0;
  std::vector<double> refined(s.tasks.size(), 0.0);
  for (auto _ : state) {
    const size_t i = k++ % s.tasks.size();
    state.PauseTiming();
    if (!kept) ws.refine.reset();  // the oracle's problem built in the refine
    if (planner.Plan(s.tasks[i], &ws) != learning::PlanStatus::kOk) {
      state.SkipWithError("plan failed");
      break;
    }
    state.ResumeTiming();
    const ocp::OracleSolution sol = learning::Refine(s.robot, planner, &ws, ro);
    state.PauseTiming();
    iterations += sol.iterations;
    solves += 1;
    refined[i] = ocp::EvaluateEnergy(s.robot.model, *sol.trajectory).energy_j;
    state.ResumeTiming();
  }
  double saved = 0, ocp_saved = 0;
  for (size_t i = 0; i < s.tasks.size(); ++i) {
    saved += prior[i] - refined[i];
    ocp_saved += prior[i] - optimum[i];
  }
  state.counters["iterations"] = iterations / std::max(1.0, solves);
  if (k >= s.tasks.size()) state.counters["ocp_share"] = saved / ocp_saved;
  state.SetLabel(std::string(name) + (kept ? " NN + refine" : " NN + refine, problem rebuilt"));
}

}  // namespace

BENCHMARK_CAPTURE(BM_Refine, pendulum, "pendulum")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Refine, scara, "scara")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Refine, ur5e, "ur5e")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Refine, ur5e_fresh, "ur5e", false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Refine, pendulum_fresh, "pendulum", false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, pendulum_nn, "pendulum", false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, pendulum_gp, "pendulum", true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Oracle, pendulum, "pendulum")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, scara_nn, "scara", false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, scara_gp, "scara", true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Oracle, scara, "scara")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, ur5e_nn, "ur5e", false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, ur5e_nn_float64, "ur5e", false, Variant::kFloat64)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, ur5e_nn_before, "ur5e", false, Variant::kDoubleTwoFullSteps)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, pendulum_nn_float64, "pendulum", false, Variant::kFloat64)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, pendulum_nn_before, "pendulum", false, Variant::kDoubleTwoFullSteps)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, ur5e_gp, "ur5e", true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plan, ur5e_gp_before, "ur5e", true, Variant::kDoubleTwoFullSteps)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Oracle, ur5e, "ur5e")->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
