// The benchmarks' regressors at the paper's sizes, without training (plan time does not depend
// on the weights' values): per robot, 16 seeded tasks inside the training ranges
// (task_sampler.h), an NN ensemble of 10 x (50-50) for the pendulum and SCARA, 6 x (100-100) for
// the UR5e, with their seeded initial weights, and a GP with 100 inducing points fitted to 400
// synthetic rows over those tasks (no hyperparameter iterations). Header-only, for the
// benchmark programs.
#pragma once

#include <random>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/residual_dataset.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::benchmarks {

struct Setup {
  dynamics::Robot robot;
  std::vector<ocp::Task> tasks;
  double rate_hz;
  learning::NnEnsemble ensemble;
  learning::GpRegressor gp;
};

inline Setup MakeSetup(const char* name) {
  Setup s{dynamics::LoadRobot(name), {}, 0.0, {}, {}};
  experiments::TaskSampler sampler(s.robot, 42);
  for (int k = 0; k < 16; ++k) s.tasks.push_back(sampler.Next());
  const int n = s.robot.model.nv();
  const bool ur = s.robot.name == "ur5e";
  s.rate_hz = ur ? 50.0 : 100.0;
  s.ensemble.robot = s.robot.name;
  for (int m = 0; m < (ur ? 6 : 10); ++m) {
    learning::ResidualNetwork net(learning::TargetKind::kResidual, n,
                                  ur ? std::vector<int>{100, 100} : std::vector<int>{50, 50});
    net.parameters = net.mlp().InitialParameters(m + 1);
    s.ensemble.members.push_back(net);
  }
  // 400 synthetic rows over the tasks' inputs.
  learning::ResidualDataset d;
  d.nv = n;
  d.system = d.robot = s.robot.name;
  d.hash = "0";
  d.inputs.resize(400, 2 * n + 2);
  d.residual.resize(400, n);
  d.q.resize(400, n);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int r = 0; r < 400; ++r) {
    const ocp::Task& t = s.tasks[r % s.tasks.size()];
    const double xi = u(rng);
    d.inputs.row(r) << xi, t.q0.transpose(), t.qf.transpose(), t.tf;
    d.residual.row(r).setConstant(xi * xi * (1 - xi) * (1 - xi) * u(rng));
    d.q.row(r) = d.residual.row(r);
    d.trajectory.push_back(r % 16);
  }
  learning::GpTrainOptions o;
  o.inducing = 100;
  o.max_iterations = 0;
  learning::TrainGp(&s.gp, learning::TargetKind::kResidual, d, d.Subset({0}), o);
  return s;
}

}  // namespace ecotraj::benchmarks
