#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ecotraj/experiments/reproduce/planning.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/experiments/reproduce/statistics.h"

namespace ecotraj::experiments::reproduce {
namespace {

// Seeded random tasks: inside = the box of the grid's tasks, outside = the joint limits (capped
// at +-2 pi) with tf from half the shortest to twice the longest.
std::vector<ocp::Task> RandomTasks(const Context& context, bool outside, int count, unsigned seed) {
  const dynamics::Model& model = context.robot.model;
  const int n = model.nv();
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(n, 1e9), hi = -lo;
  double tlo = 1e9, thi = 0;
  for (const EvaluationTask& t : context.grid_tasks) {
    lo = lo.cwiseMin(t.task.q0).cwiseMin(t.task.qf);
    hi = hi.cwiseMax(t.task.q0).cwiseMax(t.task.qf);
    tlo = std::min(tlo, t.task.tf);
    thi = std::max(thi, t.task.tf);
  }
  if (outside) {
    for (int i = 0; i < n; ++i) {
      lo(i) = std::max(model.limits[i].lower, -2 * M_PI);
      hi(i) = std::min(model.limits[i].upper, 2 * M_PI);
    }
    tlo *= 0.5;
    thi *= 2.0;
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<ocp::Task> tasks;
  for (int k = 0; k < count; ++k) {
    ocp::Task t{Eigen::VectorXd(n), Eigen::VectorXd(n), tlo + (thi - tlo) * u(rng)};
    for (int i = 0; i < n; ++i) {
      t.q0(i) = lo(i) + (hi(i) - lo(i)) * u(rng);
      t.qf(i) = lo(i) + (hi(i) - lo(i)) * u(rng);
    }
    tasks.push_back(t);
  }
  return tasks;
}

}  // namespace

bool BoundaryStage(const Context& context) {
  const ReproduceOptions& options = context.options;
  const int count = options.quick ? std::min(options.bc_tasks, 500) : options.bc_tasks;
  Table table({"model",
               "set",
               "tasks",
               "planned",
               {"max_boundary_error", "%.3g"},
               {"mean_boundary_error", "%.3g"},
               "target"},
              context.system + ": boundary error over seeded random tasks");
  bool passed = true;
  Progress progress(context.log, "  " + context.system + " boundary check", "plans");
  const int total = 4 * 2 * count;
  int done = 0;
  for (const ModelChoice& model : {kResidualNn, kResidualGp, kNaiveNn, kNaiveGp}) {
    const bool naive = model.target == learning::TargetKind::kNaive;
    const learning::Planner planner = PlannerOn(context, model);
    learning::PlannerWorkspace ws(planner);
    for (bool outside : {false, true}) {
      std::vector<double> errors;
      for (const ocp::Task& t : RandomTasks(context, outside, count, outside ? 77 : 76)) {
        if (planner.Plan(t, &ws) == learning::PlanStatus::kOk)
          errors.push_back(ws.result.boundary_error);
        progress(++done, total);
      }
      const double worst = Max(errors);
      // The residual models keep the boundary conditions by construction.
      if (!naive && !(worst <= 1e-12)) passed = false;
      table.AddRow({model.name, outside ? "far outside" : "inside", count,
                    static_cast<int>(errors.size()), worst, Mean(errors), naive ? "" : "<= 1e-12"});
    }
  }
  context.PrintTable(table, "boundary");
  return passed;
}

}  // namespace ecotraj::experiments::reproduce
