#include <algorithm>
#include <exception>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/experiments/reproduce/paper_results.h"
#include "ecotraj/experiments/reproduce/planning.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/experiments/reproduce/statistics.h"

namespace ecotraj::experiments::reproduce {

bool SavingsStage(const Context& context) {
  const std::string& system = context.system;
  std::ostringstream per_task;
  per_task.precision(10);
  per_task << "set,task,ocp_saving,nn_saving,mu_nn_saving,gp_saving,mu_gp_saving,nn_uncertainty,"
              "gp_uncertainty,nn_score_error,gp_score_error,nn_polished_saving,"
              "gp_polished_saving,nne_saving,nne_polished_saving,nne_score_error\n";
  Table table({"set",
               "tasks",
               {"OCP_%", "%.2f"},
               {"NN_%", "%.2f"},
               {"muNN_%", "%.2f"},
               {"GP_%", "%.2f"},
               {"muGP_%", "%.2f"},
               {"NN_share_%", "%.1f"},
               {"GP_share_%", "%.1f"},
               {"NN_polished_share_%", "%.1f"},
               {"GP_polished_share_%", "%.1f"},
               {"NNe_share_%", "%.1f"},
               {"NNe_polished_share_%", "%.1f"},
               {"max_score_error", "%.2g"},
               {"paper_OCP_%", "%.1f"},
               {"paper_NN_%", "%.1f"},
               {"paper_muNN_%", "%.1f"},
               {"paper_GP_%", "%.1f"},
               {"paper_muGP_%", "%.1f"}},
              system + ": saving vs the cubic prior (Table III for the pendulum)");
  const learning::Planner nn = PlannerOn(context, kResidualNn);
  const learning::Planner gp = PlannerOn(context, kResidualGp);
  const learning::Planner nne = PlannerOn(context, kEnergyNn);
  learning::PlannerWorkspace nn_ws(nn), gp_ws(gp), nne_ws(nne);
  ViolinPlot violin;
  violin.title = system + ": saving vs the cubic prior";
  violin.y_label = "saving (%)";
  BarChart bars;
  bars.title = system + ": mean saving vs the cubic prior";
  bars.y_label = "saving (%)";
  bars.groups = {"OCP", "NN", "muNN", "GP", "muGP"};
  bool passed = true;
  Progress progress(context.log, "  " + system + " savings", "tasks");
  const int total = static_cast<int>(context.inside_tasks.size() + context.outside_tasks.size());
  int done = 0;
  for (const std::string set : {"inside", "outside"}) {
    const std::vector<EvaluationTask>& tasks =
        set == "inside" ? context.inside_tasks : context.outside_tasks;
    // Savings in %: the OCP's; the best (b) and mean (m) candidates' and the returned (polished,
    // p) trajectory's of the NN (n), GP (g) and energy-trained NN (e) planners.
    std::vector<double> ocp, bn, mn, bg, mg, pn, pg, be, pe, score_error;
    for (size_t k = 0; k < tasks.size(); ++k) {
      const EvaluationTask& t = tasks[k];
      const PlanOutcome a = PlanOnce(nn, &nn_ws, t.task), b = PlanOnce(gp, &gp_ws, t.task),
                        e = PlanOnce(nne, &nne_ws, t.task);
      progress(++done, total);
      if (!a.ok || !b.ok || !e.ok) {
        context.log << "  warning: planning failed on " << set << " task " << k << "\n";
        passed = false;
        continue;
      }
      ocp.push_back(100 * Saving(t.prior_energy_j, t.ocp_energy_j));
      bn.push_back(100 * Saving(t.prior_energy_j, a.best_energy));
      mn.push_back(100 * Saving(t.prior_energy_j, a.mean_energy));
      bg.push_back(100 * Saving(t.prior_energy_j, b.best_energy));
      mg.push_back(100 * Saving(t.prior_energy_j, b.mean_energy));
      pn.push_back(100 * Saving(t.prior_energy_j, a.returned_energy));
      pg.push_back(100 * Saving(t.prior_energy_j, b.returned_energy));
      be.push_back(100 * Saving(t.prior_energy_j, e.best_energy));
      pe.push_back(100 * Saving(t.prior_energy_j, e.returned_energy));
      per_task << set << "," << k << "," << ocp.back() << "," << bn.back() << "," << mn.back()
               << "," << bg.back() << "," << mg.back() << "," << a.uncertainty << ","
               << b.uncertainty << "," << a.score_error << "," << b.score_error << "," << pn.back()
               << "," << pg.back() << "," << be.back() << "," << pe.back() << "," << e.score_error
               << "\n";
      score_error.push_back(std::max({a.score_error, b.score_error, e.score_error}));
    }
    const std::optional<PaperSavings> paper = PaperTable3(system, set == "inside");
    const PaperSavings p = paper.value_or(PaperSavings{});
    const auto paper_cell = [&](double v) { return paper ? Cell(v) : Cell(); };
    table.AddRow({set, static_cast<int>(ocp.size()), Mean(ocp), Mean(bn), Mean(mn), Mean(bg),
                  Mean(mg), 100 * Mean(bn) / Mean(ocp), 100 * Mean(bg) / Mean(ocp),
                  100 * Mean(pn) / Mean(ocp), 100 * Mean(pg) / Mean(ocp),
                  100 * Mean(be) / Mean(ocp), 100 * Mean(pe) / Mean(ocp), Max(score_error),
                  paper_cell(p.ocp), paper_cell(p.nn), paper_cell(p.mu_nn), paper_cell(p.gp),
                  paper_cell(p.mu_gp)});
    for (const auto& [name, v] : std::vector<std::pair<std::string, std::vector<double>>>{
             {"OCP", ocp}, {"NN", bn}, {"muNN", mn}, {"GP", bg}, {"muGP", mg}}) {
      violin.samples.push_back({name + " " + set, v});
    }
    bars.series.push_back({set, {Mean(ocp), Mean(bn), Mean(mn), Mean(bg), Mean(mg)}});
  }
  context.PrintTable(table, "savings");
  try {
    WriteFileAtomically(context.results_dir + "/per_task.csv", per_task.str());
  } catch (const std::exception& e) {
    context.log << "  warning: " << e.what() << "\n";
  }
  context.Warn(RenderViolinPlot(violin, context.results_dir, "savings_violin"));
  context.Warn(RenderBarChart(bars, context.results_dir, "savings"));
  return passed;
}

}  // namespace ecotraj::experiments::reproduce
