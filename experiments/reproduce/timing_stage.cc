#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "ecotraj/experiments/reproduce/planning.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/experiments/reproduce/statistics.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/learning/planner/refine.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/ipopt/ipopt_oracle.h"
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

// The learned planners beside the kind of solver the paper compares with: IPOPT on a direct
// transcription (ocp/ipopt/ipopt_oracle.h, default settings) and the oracle, each from the cubic
// prior (cold) and warm-started from the NN planner's returned trajectory (the warm times
// include the plan), on the first kVsIpoptTasksPerSet tasks of each set (IPOPT costs about
// 0.3-0.5 s per UR5e solve). No verification in the timed calls; the solvers are run to
// convergence (the oracle's warm start is learning::Refine with the oracle's full iteration
// budget; IPOPT within kIpoptBudgetS a solve, so one hard task cannot stall the chain: a solve
// stopped there counts as not converged). max_dE/E: the largest |E - E_oracle,cold| /
// |E_oracle,cold| over the tasks where both solves converged (untimed dense energy evaluation).
constexpr size_t kVsIpoptTasksPerSet = 8;
constexpr double kIpoptBudgetS = 30.0;

void TimingVsIpopt(const Context& context) {
  const std::string& system = context.system;
  const size_t per_set = context.options.quick ? 2 : kVsIpoptTasksPerSet;
  std::vector<ocp::Task> tasks;
  for (const auto* set : {&context.inside_tasks, &context.outside_tasks}) {
    for (size_t k = 0; k < std::min(per_set, set->size()); ++k) tasks.push_back((*set)[k].task);
  }
  ocp::OracleOptions oracle_options = context.config.oracle;
  oracle_options.verify = false;
  const ocp::MinEnergyOracle oracle(context.robot, oracle_options);
  ocp::IpoptOptions ipopt_options;
  ipopt_options.verify = false;
  ipopt_options.limits = oracle_options.limits;
  ipopt_options.max_solver_time_s = kIpoptBudgetS;
  const ocp::IpoptOracle ipopt(context.robot, ipopt_options);
  const learning::Planner nn = PlannerOn(context, kResidualNn);
  const learning::Planner gp = PlannerOn(context, kResidualGp);
  learning::PlannerWorkspace nn_ws(nn), gp_ws(gp);
  learning::RefineOptions refine;
  refine.oracle = oracle_options;

  enum { kIpoptCold, kIpoptWarm, kOracleCold, kOracleWarm, kNn, kGp, kMethods };
  struct Column {
    std::vector<double> t, error;
    int converged = 0;
  };
  std::vector<Column> c(kMethods);
  Progress progress(context.log, "  " + system + " IPOPT comparison", "tasks");
  for (size_t k = 0; k < tasks.size(); ++k) {
    const ocp::Task& task = tasks[k];
    auto start = Clock::now();
    const ocp::OracleSolution oracle_cold = oracle.Solve(task);
    c[kOracleCold].t.push_back(SecondsSince(start));
    const double reference = oracle_cold.converged() ? oracle_cold.energy.energy_j : std::nan("");
    auto record = [&](int method, const ocp::OracleSolution& s, double seconds) {
      c[method].t.push_back(seconds);
      if (!s.converged()) return;
      ++c[method].converged;
      if (std::isfinite(reference)) {
        c[method].error.push_back(std::abs(s.energy.energy_j - reference) / std::abs(reference));
      }
    };
    if (oracle_cold.converged()) ++c[kOracleCold].converged;
    start = Clock::now();
    const ocp::OracleSolution ipopt_cold = ipopt.Solve(task);
    record(kIpoptCold, ipopt_cold, SecondsSince(start));
    if (gp.Plan(task, &gp_ws) == learning::PlanStatus::kOk) {
      c[kGp].t.push_back(gp_ws.result.plan_time_s);
    }
    if (nn.Plan(task, &nn_ws) == learning::PlanStatus::kOk) {
      const double plan_s = nn_ws.result.plan_time_s;
      c[kNn].t.push_back(plan_s);
      // The plan's returned trajectory (untimed view; the plan itself is timed above).
      const std::unique_ptr<ocp::Trajectory> plan =
          learning::CandidateTrajectory(nn, &nn_ws, nn_ws.result.returned);
      start = Clock::now();
      const ocp::OracleSolution warm = ipopt.Solve(task, *plan);
      record(kIpoptWarm, warm, plan_s + SecondsSince(start));
      start = Clock::now();
      const ocp::OracleSolution refined = learning::Refine(context.robot, nn, &nn_ws, refine);
      record(kOracleWarm, refined, plan_s + SecondsSince(start));
    }
    progress(static_cast<int>(k + 1), static_cast<int>(tasks.size()));
  }
  const double ipopt_median = Quantile(c[kIpoptCold].t, 0.5);
  const double oracle_median = Quantile(c[kOracleCold].t, 0.5);
  Table table({"method",
               "tasks",
               "converged",
               {"median_ms", "%.4g"},
               {"p95_ms", "%.4g"},
               {"speed_up_vs_ipopt", "%.3g"},
               {"speed_up_vs_oracle", "%.3g"},
               {"max_dE/E_vs_oracle", "%.2g"}},
              system + ": the planners beside IPOPT " + ocp::IpoptVersion() +
                  " (MUMPS, direct collocation, N = " + std::to_string(ipopt_options.intervals) +
                  ") and the oracle, cold (cubic prior) and warm-started from the NN plan (plan "
                  "time included), solved to convergence, no verification; the first " +
                  std::to_string(per_set) +
                  " tasks of each set; the paper: 2-3 orders of magnitude faster than solving "
                  "the OCP");
  const std::string names[kMethods] = {
      "IPOPT, cold",
      "IPOPT, warm from the NN plan",
      "oracle (Ceres), cold",
      "oracle, warm from the NN plan (refine)",
      "NN ensemble, " + std::to_string(context.settings.members) + " members",
      "GP, " + std::to_string(context.settings.gp_samples) + " samples"};
  for (int m = 0; m < kMethods; ++m) {
    const Column& col = c[m];
    const double median = Quantile(col.t, 0.5);
    const bool solver = m <= kOracleWarm;
    table.AddRow(
        {names[m], static_cast<int>(col.t.size()), solver ? Cell(col.converged) : Cell(""),
         1e3 * median, 1e3 * Quantile(col.t, 0.95), ipopt_median / median, oracle_median / median,
         solver && m != kOracleCold && !col.error.empty() ? Cell(Max(col.error)) : Cell("")});
  }
  context.PrintTable(table, "timing_vs_ipopt");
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
  if (ocp::IpoptAvailable()) TimingVsIpopt(context);
}

}  // namespace ecotraj::experiments::reproduce
