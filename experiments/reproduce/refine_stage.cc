#include <algorithm>
#include <cstddef>
#include <vector>

#include "ecotraj/experiments/reproduce/planning.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/experiments/reproduce/statistics.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/learning/planner/refine.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::experiments::reproduce {

void RefineStage(const Context& context) {
  Table table({"budget_iterations",
               "tasks",
               {"NNe_share_%", "%.2f"},
               {"median_time_ms", "%.3g"},
               {"within_tf/10_%", "%.0f"}},
              context.system +
                  ": refine (oracle warm-started from the energy-trained NN planner's "
                  "trajectory), inside tasks; share of the OCP's saving");
  const learning::Planner nn = PlannerOn(context, kEnergyNn);
  learning::PlannerWorkspace ws(nn);
  LinePlot plot;
  plot.title = context.system + ": refine";
  Panel panel{"", "iteration budget", "share of the OCP saving (%)", false, {}};
  Series series{"NNe + refine", {}, {}};
  const std::vector<EvaluationTask>& inside = context.inside_tasks;
  const size_t count = std::min<size_t>(inside.size(), context.options.quick ? 3 : 20);
  const std::vector<int> budgets = {0, 1, 2, 3, 5, 10, 20};
  Progress progress(context.log, "  " + context.system + " refine", "plans");
  const int total = static_cast<int>(budgets.size() * count);
  int done = 0;
  for (int budget : budgets) {
    std::vector<double> model_saving, ocp_saving, times;
    int within = 0;
    for (size_t k = 0; k < count; ++k) {
      const EvaluationTask& t = inside[k];
      progress(++done, total);
      if (nn.Plan(t.task, &ws) != learning::PlanStatus::kOk) continue;
      double energy = ocp::EvaluateEnergy(context.robot.model, *learning::CandidateTrajectory(
                                                                   nn, &ws, ws.result.returned))
                          .energy_j;
      double time = ws.result.plan_time_s;
      if (budget > 0) {
        learning::RefineOptions refine;
        refine.oracle = context.config.oracle;
        refine.oracle.max_iterations = budget;
        // The timed refine is the solve and its limits check: the energy quadratures (the
        // prior's is the task's, the solution's only scores the share) come after it.
        refine.oracle.verify = false;
        refine.oracle.prior_energy = false;
        refine.oracle.solution_energy = false;
        const auto start = Clock::now();
        const ocp::OracleSolution s = learning::Refine(context.robot, nn, &ws, refine);
        time += SecondsSince(start);
        if (s.trajectory && s.status != ocp::SolveStatus::kFailed) {
          energy = std::min(
              energy, ocp::EvaluateEnergy(context.robot.model, *s.trajectory, refine.oracle.energy)
                          .energy_j);
        }
      }
      model_saving.push_back(Saving(t.prior_energy_j, energy));
      ocp_saving.push_back(Saving(t.prior_energy_j, t.ocp_energy_j));
      times.push_back(time);
      if (time <= t.task.tf / 10.0) ++within;
    }
    const double share = 100 * Mean(model_saving) / Mean(ocp_saving);
    table.AddRow({budget, static_cast<int>(times.size()), share, 1e3 * Quantile(times, 0.5),
                  100.0 * within / std::max<size_t>(1, times.size())});
    series.x.push_back(budget);
    series.y.push_back(share);
  }
  panel.series.push_back(series);
  plot.panels.push_back(panel);
  context.PrintTable(table, "refine");
  context.Warn(RenderLinePlot(plot, context.results_dir, "refine"));
}

}  // namespace ecotraj::experiments::reproduce
