#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "ecotraj/experiments/reproduce/planning.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/residual_spline.h"

namespace ecotraj::experiments::reproduce {

void ExamplesStage(const Context& context) {
  ocp::OracleOptions oracle_options = context.config.oracle;
  oracle_options.verify = false;
  const ocp::MinEnergyOracle oracle(context.robot, oracle_options);
  const learning::Planner nn = PlannerOn(context, kResidualNn);
  const learning::Planner gp = PlannerOn(context, kResidualGp);
  learning::PlannerWorkspace nn_ws(nn), gp_ws(gp);
  const int n = context.robot.model.nv();
  for (const std::string set : {"inside", "outside"}) {
    const std::vector<EvaluationTask>& tasks =
        set == "inside" ? context.inside_tasks : context.outside_tasks;
    if (tasks.empty()) continue;
    const ocp::Task& task = tasks.front().task;
    const ocp::OracleSolution s = oracle.Solve(task);
    if (nn.Plan(task, &nn_ws) != learning::PlanStatus::kOk ||
        gp.Plan(task, &gp_ws) != learning::PlanStatus::kOk)
      continue;
    const auto traj_nn = learning::CandidateTrajectory(nn, &nn_ws, nn_ws.result.returned);
    const auto traj_gp = learning::CandidateTrajectory(gp, &gp_ws, gp_ws.result.returned);
    const ocp::ResidualSplineTrajectory prior(task, 5, 1);
    LinePlot plot;
    plot.title = context.system + ": example " + set + " task";
    plot.columns = n > 3 ? 3 : n;
    for (int j = 0; j < n; ++j) {
      Panel panel{"joint " + std::to_string(j + 1), "t (s)", "q (rad)", false, {}};
      const std::vector<std::pair<std::string, const ocp::Trajectory*>> lines = {
          {"cubic prior", &prior},
          {"OCP", s.trajectory.get()},
          {"NN", traj_nn.get()},
          {"GP", traj_gp.get()}};
      for (const auto& [name, traj] : lines) {
        Series series{name, {}, {}};
        Eigen::VectorXd q(n), v(n), a(n);
        for (int k = 0; k <= 100; ++k) {
          const double t = task.tf * k / 100.0;
          traj->Evaluate(t, q, v, a);
          series.x.push_back(t);
          series.y.push_back(q(j));
        }
        panel.series.push_back(series);
      }
      plot.panels.push_back(panel);
    }
    context.Warn(RenderLinePlot(plot, context.results_dir, "example_" + set));
  }
}

}  // namespace ecotraj::experiments::reproduce
