#include <string>
#include <vector>

#include "ecotraj/experiments/reproduce/paper_results.h"
#include "ecotraj/experiments/reproduce/planning.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/experiments/reproduce/statistics.h"

namespace ecotraj::experiments::reproduce {

void AblationStage(const Context& context) {
  Table table({"model",
               "set",
               "tasks",
               {"mean_boundary_error_rad", "%.3g"},
               {"max_boundary_error_rad", "%.3g"},
               "paper_mean_rad"},
              context.system +
                  ": ablation, boundary violations (max of |q(0)-q0|, |q(tf)-qf|, "
                  "|v(0)|, |v(tf)|)");
  Progress progress(context.log, "  " + context.system + " ablation", "plans");
  const int total = 4 * static_cast<int>(context.grid_tasks.size() + context.inside_tasks.size() +
                                         context.outside_tasks.size());
  int done = 0;
  for (const ModelChoice& model : {kResidualNn, kNaiveNn, kResidualGp, kNaiveGp}) {
    const bool naive = model.target == learning::TargetKind::kNaive;
    const learning::Planner planner = PlannerOn(context, model);
    learning::PlannerWorkspace ws(planner);
    for (const std::string set : {"training", "inside", "outside"}) {
      const std::vector<EvaluationTask>& tasks = set == "training" ? context.grid_tasks
                                                 : set == "inside" ? context.inside_tasks
                                                                   : context.outside_tasks;
      std::vector<double> errors;
      for (const EvaluationTask& t : tasks) {
        if (planner.Plan(t.task, &ws) == learning::PlanStatus::kOk)
          errors.push_back(ws.result.boundary_error);
        progress(++done, total);
      }
      const Cell paper = naive && set == "training"
                             ? Cell(PaperNaiveBoundaryError(model.regressor == Regressor::kGp))
                             : Cell();
      table.AddRow(
          {model.name, set, static_cast<int>(errors.size()), Mean(errors), Max(errors), paper});
    }
  }
  context.PrintTable(table, "ablation");
}

}  // namespace ecotraj::experiments::reproduce
