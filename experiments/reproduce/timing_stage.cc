#include <Eigen/Core>
#include <algorithm>
#include <string>
#include <vector>

#include "ecotraj/experiments/reproduce/planning.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/experiments/reproduce/statistics.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::experiments::reproduce {
namespace {

// The planners timed per model: as shipped, with exact output, and without the polish (the
// paper's planner).
enum Variant { kShipped = 0, kExactOutput = 1, kNoPolish = 2 };
constexpr const char* kVariantSuffix[3] = {"", ", exact output", ", no polish (paper)"};

learning::PlannerOptions TimedPlannerOptions(const Context& context, Variant variant) {
  learning::PlannerOptions options = StagePlannerOptions(context.settings);
  options.output_rate_hz = context.config.sample_rate_hz;
  options.exact_output = variant == kExactOutput;
  if (variant == kNoPolish) options.polish_iterations = 0;
  return options;
}

// The largest difference of the planner's interpolated output from the regressor evaluated at
// every output point, over `tasks` (untimed): q (rad), v (rad/s), a (rad/s^2).
struct OutputError {
  double q = 0, v = 0, a = 0;
};
OutputError MeasureOutputError(const learning::Planner& planner, learning::PlannerWorkspace* ws,
                               const std::vector<ocp::Task>& tasks) {
  OutputError e;
  for (const ocp::Task& task : tasks) {
    if (planner.Plan(task, ws) != learning::PlanStatus::kOk) continue;
    const learning::PlanResult& r = ws->result;
    Eigen::MatrixXd q(r.q.rows(), r.points), v = q, a = q;
    learning::EvaluateCandidate(planner, ws, r.returned, r.t.data(), r.points, q, v, a);
    e.q = std::max(e.q, (r.q.leftCols(r.points) - q).cwiseAbs().maxCoeff());
    e.v = std::max(e.v, (r.v.leftCols(r.points) - v).cwiseAbs().maxCoeff());
    e.a = std::max(e.a, (r.a.leftCols(r.points) - a).cwiseAbs().maxCoeff());
  }
  return e;
}

}  // namespace

void TimingStage(const Context& context) {
  const std::string& system = context.system;
  // Oracle on (up to) 10 tasks of each set, timed whole (no verification).
  ocp::OracleOptions oracle_options = context.config.oracle;
  oracle_options.verify = false;
  const ocp::MinEnergyOracle oracle(context.robot, oracle_options);
  std::vector<double> oracle_t, limit;
  std::vector<ocp::Task> tasks;
  // Oracle solves, then 2 models x 3 variants x 3 repetitions, and the shipped variants' output
  // errors, over every task.
  const int all = static_cast<int>(context.inside_tasks.size() + context.outside_tasks.size());
  const int total = static_cast<int>(std::min<size_t>(10, context.inside_tasks.size()) +
                                     std::min<size_t>(10, context.outside_tasks.size())) +
                    2 * (3 * 3 + 1) * all;
  Progress progress(context.log, "  " + system + " timing", "plans and solves");
  int done = 0;
  for (const auto* set : {&context.inside_tasks, &context.outside_tasks}) {
    for (size_t k = 0; k < set->size(); ++k) {
      tasks.push_back((*set)[k].task);
      limit.push_back((*set)[k].task.tf / 10.0);
      if (k < 10) {
        const auto start = Clock::now();
        oracle.Solve((*set)[k].task);
        oracle_t.push_back(SecondsSince(start));
        progress(++done, total);
      }
    }
  }
  const double oracle_median = Quantile(oracle_t, 0.5);
  const double limit_ms = 1e3 * Quantile(limit, 0.0);
  Table table({"method",
               "tasks",
               {"median_ms", "%.4g"},
               {"p95_ms", "%.4g"},
               {"max_ms", "%.4g"},
               {"speed_up_vs_oracle", "%.3g"},
               {"limit_tf/10_ms", "%.4g"},
               {"output_err_q_rad", "%.2g"},
               {"output_err_v_rad/s", "%.2g"},
               {"output_err_a_rad/s2", "%.2g"}},
              system + ": plan time at " +
                  std::to_string(static_cast<int>(context.config.sample_rate_hz)) +
                  " Hz output (median over tasks); output error: largest difference of the "
                  "interpolated output from the regressor evaluated at every output point");
  table.AddRow({"oracle (Ceres)", static_cast<int>(oracle_t.size()), 1e3 * oracle_median,
                1e3 * Quantile(oracle_t, 0.95), 1e3 * Max(oracle_t), 1.0, limit_ms, "", "", ""});
  const int gp_samples = context.settings.gp_samples;
  BarChart chart;
  chart.title = system + ": median plan time";
  chart.y_label = "time (ms)";
  chart.log_y = true;
  chart.groups = {"oracle", "NN ensemble", "GP (" + std::to_string(gp_samples) + " samples)",
                  "limit tf/10"};
  std::vector<double> medians = {1e3 * oracle_median};
  for (const ModelChoice& model : {kResidualNn, kResidualGp}) {
    for (Variant variant : {kShipped, kExactOutput, kNoPolish}) {
      const learning::Planner planner =
          PlannerOn(context, model, TimedPlannerOptions(context, variant));
      learning::PlannerWorkspace ws(planner);
      std::vector<double> t;
      for (int rep = 0; rep < 3; ++rep) {
        for (const ocp::Task& task : tasks) {
          if (planner.Plan(task, &ws) == learning::PlanStatus::kOk)
            t.push_back(ws.result.plan_time_s);
        }
        done += static_cast<int>(tasks.size());
        progress(done, total);
      }
      const bool shipped = variant == kShipped;
      const OutputError err = shipped ? MeasureOutputError(planner, &ws, tasks) : OutputError{};
      if (shipped) {
        done += static_cast<int>(tasks.size());
        progress(done, total);
      }
      const double median = Quantile(t, 0.5);
      if (shipped) medians.push_back(1e3 * median);
      const std::string name =
          model.regressor == Regressor::kGp
              ? "GP, " + std::to_string(gp_samples) + " samples"
              : "NN ensemble, " + std::to_string(context.settings.members) + " members";
      table.AddRow({name + kVariantSuffix[variant], static_cast<int>(t.size()), 1e3 * median,
                    1e3 * Quantile(t, 0.95), 1e3 * Max(t), oracle_median / median, limit_ms,
                    shipped ? Cell(err.q) : Cell(""), shipped ? Cell(err.v) : Cell(""),
                    shipped ? Cell(err.a) : Cell("")});
    }
  }
  medians.push_back(limit_ms);
  chart.series.push_back({"median", medians});
  context.PrintTable(table, "timing");
  context.Warn(RenderBarChart(chart, context.results_dir, "timing"));
}

}  // namespace ecotraj::experiments::reproduce
