#include <optional>
#include <string>
#include <vector>

#include "ecotraj/experiments/reproduce/paper_results.h"
#include "ecotraj/experiments/reproduce/planning.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/experiments/reproduce/statistics.h"
#include "ecotraj/learning/active_learning/active_learning.h"

namespace ecotraj::experiments::reproduce {
namespace {

learning::ActiveLearningOptions ActiveLearningOptionsFor(const Context& context) {
  const Settings& s = context.settings;
  const int k = context.options.al_k;
  learning::ActiveLearningOptions al;
  al.k = k;
  al.sample_rate_hz = context.config.sample_rate_hz;
  al.planner.samples = s.gp_samples;
  al.oracle = context.config.oracle;
  al.oracle.verify = false;
  al.threads = context.options.threads;
  al.fine_tune.weight_decay = s.weight_decay;
  al.fine_tune.max_samples_per_trajectory = s.samples_per_trajectory;
  al.fine_tune.test_interval = s.test_interval;
  al.refit.inducing = s.inducing;
  al.refit.max_iterations = s.gp_iterations;
  // Add and refit: from the current hyperparameters, with inducing points at the new rows the
  // current ones explain worst (without them far tasks would reduce no variance).
  al.refit.warm_start = true;
  al.refit.added_inducing = 5 * k;
  return al;
}

}  // namespace

void ActiveLearningStage(const Context& context) {
  const std::vector<EvaluationTask>& outside = context.outside_tasks;
  if (outside.size() < static_cast<size_t>(context.options.al_k)) return;
  std::vector<ocp::Task> pool;
  for (const EvaluationTask& t : outside) pool.push_back(t.task);
  Table table({"model",
               "task",
               {"uncertainty_before", "%.3g"},
               {"uncertainty_after", "%.3g"},
               {"saving_before_%", "%.2f"},
               {"saving_after_%", "%.2f"},
               {"OCP_%", "%.2f"},
               {"paper_before_%", "%.2f"},
               {"paper_after_%", "%.2f"},
               {"paper_OCP_%", "%.2f"}},
              context.system + ": active learning, the " + std::to_string(context.options.al_k) +
                  " most uncertain outside tasks added (Table IV)");
  const dynamics::Model& model = context.robot.model;
  for (bool gp : {true, false}) {
    const learning::ActiveLearningOptions al = ActiveLearningOptionsFor(context);
    // Copies: active learning grows the data and refits these.
    learning::ResidualDataset train = context.train_set, test = context.test_set;
    learning::NnEnsemble nn = context.models.nn;
    learning::GpRegressor g = context.models.gp;
    // Savings on the pool before.
    const learning::Planner before =
        gp ? learning::Planner(model, g, al.planner) : learning::Planner(model, nn, al.planner);
    learning::PlannerWorkspace before_ws(before);
    std::vector<double> saving_before(pool.size());
    const std::string name = gp ? "GP" : "NN";
    Progress progress(context.log, "  " + context.system + " active learning " + name + ": pool",
                      "tasks");
    for (size_t k = 0; k < pool.size(); ++k) {
      const PlanOutcome r = PlanOnce(before, &before_ws, pool[k]);
      saving_before[k] = 100 * Saving(outside[k].prior_energy_j, r.best_energy);
      progress(static_cast<int>(k + 1), static_cast<int>(pool.size()));
    }
    context.log << "  " << context.system << " active learning " << name << ": adding the "
                << context.options.al_k << " most uncertain tasks (oracle) and "
                << (gp ? "refitting" : "fine-tuning") << "...\n"
                << std::flush;
    const learning::ActiveLearningReport report =
        gp ? learning::ActiveLearn(context.robot, pool, al, &g, &train, &test)
           : learning::ActiveLearn(context.robot, pool, al, &nn, &train, &test);
    const learning::Planner after =
        gp ? learning::Planner(model, g, al.planner) : learning::Planner(model, nn, al.planner);
    learning::PlannerWorkspace after_ws(after);
    const std::optional<PaperActiveLearning> paper = PaperTable4(context.system, gp);
    for (int k : report.picked) {
      const PlanOutcome r = PlanOnce(after, &after_ws, pool[k]);
      table.AddRow({gp ? "GP" : "NN (fine-tuned)", k, report.uncertainty_before[k],
                    report.uncertainty_after[k], saving_before[k],
                    100 * Saving(outside[k].prior_energy_j, r.best_energy),
                    100 * Saving(outside[k].prior_energy_j, outside[k].ocp_energy_j),
                    paper ? Cell(paper->before) : Cell(), paper ? Cell(paper->after) : Cell(),
                    paper ? Cell(paper->ocp) : Cell()});
    }
  }
  context.PrintTable(table, "active_learning");
}

}  // namespace ecotraj::experiments::reproduce
