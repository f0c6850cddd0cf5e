#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/experiments/reproduce/planning.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/experiments/reproduce/statistics.h"
#include "ecotraj/learning/planner/plan_limits.h"
#include "ecotraj/learning/planner/refine.h"
#include "ecotraj/ocp/dataset/evaluation_set.h"
#include "ecotraj/ocp/limits.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::experiments::reproduce {
namespace {

// The stage's three task sets, all seeded:
//   box:  start and goal drawn as an inside evaluation set (the training box, the shortest joint
//         paths of a Cartesian grid), tf uniform in [kTfMin, kTfMax] s;
//   wide: as limits_sweep draws them, each joint within +-0.6 rad of the robot's home
//         configuration (DrawNearHome, experiments/common/task_sampler.h), tf as for box;
//   fast: drawn as wide, tf uniform in [kFastTfMin, kTfMin] s, where the limits bind (the cost
//         of feasibility is measured there).
constexpr unsigned kTaskSeed = 401, kTfSeed = 402, kWideSeed = 403, kFastSeed = 404;
constexpr double kTfMin = 0.5, kTfMax = 1.5, kFastTfMin = 0.2;

std::vector<ocp::Task> BoxTasks(const Context& context, int count) {
  ocp::EvaluationSetConfig set;
  set.count = count;
  set.seed = kTaskSeed;
  const ocp::GridExpansion drawn = ocp::DrawEvaluationSet(context.config, context.robot, set);
  std::mt19937 rng(kTfSeed);
  std::uniform_real_distribution<double> tf(kTfMin, kTfMax);
  std::vector<ocp::Task> tasks;
  for (const ocp::GridTask& t : drawn.tasks) {
    tasks.push_back(t.task);
    tasks.back().tf = tf(rng);
  }
  return tasks;
}

std::vector<ocp::Task> NearHomeTasks(const Context& context, int count, unsigned seed,
                                     double tf_min, double tf_max) {
  const Eigen::VectorXd home = HomeConfiguration(context.robot);
  std::mt19937 rng(seed);
  std::vector<ocp::Task> tasks;
  for (int k = 0; k < count; ++k) tasks.push_back(DrawNearHome(home, tf_min, tf_max, rng));
  return tasks;
}

double Share(int part, int whole) { return whole > 0 ? static_cast<double>(part) / whole : 0.0; }

// The solvers and the planner every task of the stage is measured with.
struct Solvers {
  const ocp::MinEnergyOracle& free;     // limits off
  const ocp::MinEnergyOracle& limited;  // limits on
  const learning::RefineOptions& refine;
  const learning::Planner& nn;
};

// One row of the table: `tasks` (set `set`) solved without and with the limits, and planned.
std::vector<Cell> MeasureSet(const Context& context, const Solvers& solvers, const std::string& set,
                             const std::vector<ocp::Task>& tasks) {
  learning::PlannerWorkspace ws(solvers.nn);
  int free_converged = 0, free_violating = 0, by_kind[3] = {0, 0, 0};
  double peak_torque = 0.0, peak_velocity = 0.0;  // the largest ratios of the unconstrained optima
  int converged = 0, infeasible = 0, other = 0;
  std::vector<double> cost;  // 100 (E_constrained / E_unconstrained - 1), % extra energy
  int planned = 0, plan_violating = 0, repaired = 0;
  std::vector<double> repair_ms;
  Progress progress(context.log, "  " + context.system + " limits (" + set + ")", "tasks");
  const int total = static_cast<int>(tasks.size());
  for (int k = 0; k < total; ++k) {
    const ocp::Task& task = tasks[k];
    const ocp::OracleSolution u = solvers.free.Solve(task);
    bool free_violates = false;
    if (u.converged()) {
      ++free_converged;
      const ocp::LimitsReport r = ocp::CheckLimits(context.robot.model, *u.trajectory);
      free_violates = !r.feasible;
      peak_torque = std::max(peak_torque, r.max_torque_ratio);
      peak_velocity = std::max(peak_velocity, r.max_velocity_ratio);
      if (free_violates) {
        ++free_violating;
        bool kind_violated[3] = {false, false, false};
        for (const ocp::ActiveLimit& a : r.active)
          if (a.violated) kind_violated[static_cast<int>(a.kind)] = true;
        for (int i = 0; i < 3; ++i) by_kind[i] += kind_violated[i];
      }
    }
    const ocp::OracleSolution c = solvers.limited.Solve(task);
    if (c.converged()) {
      ++converged;
    } else if (c.status == ocp::SolveStatus::kInfeasible) {
      ++infeasible;
    } else {
      ++other;
    }
    if (free_violates && c.converged() && u.energy.energy_j != 0.0)
      cost.push_back(100.0 * (c.energy.energy_j / u.energy.energy_j - 1.0));

    solvers.nn.Plan(task, &ws);
    if (learning::CheckPlanLimits(solvers.nn, &ws) == learning::PlanStatus::kLimitsViolated) {
      ++planned;
      ++plan_violating;
      const auto start = Clock::now();
      const ocp::OracleSolution s =
          learning::Refine(context.robot, solvers.nn, &ws, solvers.refine);
      repair_ms.push_back(1e3 * SecondsSince(start));
      if (s.trajectory && s.limits.checked && s.limits.feasible) ++repaired;
    } else if (ws.result.status == learning::PlanStatus::kOk) {
      ++planned;
    }
    progress(k + 1, total);
  }

  auto or_empty = [](double x) { return std::isnan(x) ? Cell() : Cell(x); };
  return {set,
          total,
          free_converged,
          Share(free_violating, free_converged),
          Share(by_kind[0], free_converged),
          Share(by_kind[1], free_converged),
          Share(by_kind[2], free_converged),
          peak_torque,
          peak_velocity,
          converged,
          infeasible,
          other,
          static_cast<int>(cost.size()),
          or_empty(Quantile(cost, 0.5)),
          or_empty(Mean(cost)),
          planned,
          plan_violating,
          Share(plan_violating, planned),
          repaired,
          Share(repaired, plan_violating),
          or_empty(Quantile(repair_ms, 0.5)),
          or_empty(Quantile(repair_ms, 0.95))};
}

}  // namespace

void LimitsStage(const Context& context) {
  if (!ocp::HasLimits(context.robot.model)) {
    context.log << "  " << context.system << " limits: the robot has no joint limits, skipped\n";
    return;
  }
  const int count = context.options.quick ? 20 : 200;

  ocp::OracleOptions free_options = context.config.oracle, limited_options = context.config.oracle;
  free_options.verify = limited_options.verify = false;
  free_options.limits = false;
  limited_options.limits = true;
  const ocp::MinEnergyOracle free(context.robot, free_options),
      limited(context.robot, limited_options);
  // Refine's default budget (10 iterations per solve) on the constrained oracle.
  learning::RefineOptions refine;
  refine.oracle = limited_options;
  refine.oracle.max_iterations = learning::RefineOptions().oracle.max_iterations;
  const learning::Planner nn = PlannerOn(context, kEnergyNn);
  const Solvers solvers{free, limited, refine, nn};

  Table table({"set",
               "tasks",
               "unconstrained_converged",
               {"violating_share", "%.3f"},
               {"torque_share", "%.3f"},
               {"velocity_share", "%.3f"},
               {"position_share", "%.3f"},
               {"peak_torque_ratio", "%.3f"},
               {"peak_velocity_ratio", "%.3f"},
               "constrained_converged",
               "constrained_infeasible",
               "constrained_other",
               "cost_tasks",
               {"cost_median_%", "%.2f"},
               {"cost_mean_%", "%.2f"},
               "planned",
               "plan_violating",
               {"plan_violation_rate", "%.3f"},
               "repaired",
               {"repair_rate", "%.3f"},
               {"repair_median_ms", "%.3g"},
               {"repair_p95_ms", "%.3g"}},
              context.system + ": joint limits on " + std::to_string(count) +
                  " seeded tasks per set; box = the training box, wide = each joint within "
                  "+-0.6 rad of a home configuration (outside the NN's training data), both "
                  "with tf in [0.5, 1.5] s, fast = as wide with tf in [0.2, 0.5] s; shares of the "
                  "converged unconstrained optima, peak = their "
                  "largest |u|/effort and |v|/velocity, cost = % extra energy of the "
                  "constrained optimum over the unconstrained one where the latter exceeds a "
                  "limit and both converged, energy-trained NN plans refined with the constrained "
                  "oracle");
  table.AddRow(MeasureSet(context, solvers, "box", BoxTasks(context, count)));
  table.AddRow(MeasureSet(context, solvers, "wide",
                          NearHomeTasks(context, count, kWideSeed, kTfMin, kTfMax)));
  table.AddRow(MeasureSet(context, solvers, "fast",
                          NearHomeTasks(context, count, kFastSeed, kFastTfMin, kTfMin)));
  context.PrintTable(table, "limits");
}

}  // namespace ecotraj::experiments::reproduce
