// Seeded UR5e tasks whose unconstrained optimum breaks a joint limit and whose constrained
// solve converges: each joint within +-0.6 rad of the home configuration (0, -pi/2, pi/2,
// -pi/2, -pi/2, 0), tf uniform in [0.5, 0.9] s, seed 7, drawn until `count` are kept. Shared
// by the oracle benchmark (BM_OracleLimits) and the IPOPT cross-check (--set active-limits), so
// both measure the same tasks.
#pragma once

#include <random>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/limits.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::experiments {

inline std::vector<ocp::Task> DrawActiveLimitTasks(const dynamics::Robot& robot, int count) {
  std::mt19937 rng(7);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  static const double home[6] = {0.0, -1.57, 1.57, -1.57, -1.57, 0.0};
  ocp::OracleOptions off, on;
  off.verify = on.verify = false;
  off.limits = false;
  const ocp::MinEnergyOracle free(robot, off), limited(robot, on);
  std::vector<ocp::Task> kept;
  while (static_cast<int>(kept.size()) < count) {
    ocp::Task task{Eigen::VectorXd(6), Eigen::VectorXd(6), uniform(0.5, 0.9)};
    for (int i = 0; i < 6; ++i) {
      task.q0(i) = home[i] + uniform(-0.6, 0.6);
      task.qf(i) = home[i] + uniform(-0.6, 0.6);
    }
    const ocp::OracleSolution u = free.Solve(task);
    if (!u.converged() || ocp::CheckLimits(robot.model, *u.trajectory).feasible) continue;
    if (limited.Solve(task).converged()) kept.push_back(task);
  }
  return kept;
}

}  // namespace ecotraj::experiments
