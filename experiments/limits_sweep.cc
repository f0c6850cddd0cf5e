// The joint limits over many random UR5e tasks: how often the unconstrained minimum-energy
// optimum exceeds a limit, how the constrained solves end, and whether any solve reported
// converged while a limit is exceeded (the rule of ocp/min_energy_problem.h: never).
//
// Tasks (seeded): each joint within +-0.6 rad of the training home (0, -1.57, 1.57, -1.57,
// -1.57, 0), tf uniform in [0.2, 1.5] s, drawn by DrawNearHome (experiments/common/task_sampler.h).
// Each task is solved with OracleOptions::limits off and on (default resolution, no simulation);
// every converged constrained solution is checked again independently of the oracle's own check, at
// 4x its density (256 samples per spline interval). Times are the thread CPU time of the whole
// MinEnergyOracle::Solve call.
//
//   ./build/experiments/limits_sweep [--tasks 1000] [--seed 1] [--limits-tolerance 1e-7]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/ocp/limits.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace {

// CPU time of this thread, s: robust to other processes sharing the machine.
double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ecotraj;
  int tasks = 1000;
  unsigned seed = 1;
  double tolerance = ecotraj::ocp::OracleOptions().limits_tolerance;
  for (int a = 1; a < argc; ++a) {
    const bool has_value = a + 1 < argc;
    if (std::strcmp(argv[a], "--tasks") == 0 && has_value) {
      tasks = std::atoi(argv[++a]);
    } else if (std::strcmp(argv[a], "--limits-tolerance") == 0 && has_value) {
      tolerance = std::strtod(argv[++a], nullptr);
    } else if (std::strcmp(argv[a], "--seed") == 0 && has_value) {
      seed = static_cast<unsigned>(std::strtoul(argv[++a], nullptr, 10));
    } else {
      std::fprintf(stderr, "usage: limits_sweep [--tasks N] [--seed S] [--limits-tolerance X]\n");
      return 2;
    }
  }
  if (tasks < 1) {
    std::fprintf(stderr, "error: --tasks must be >= 1\n");
    return 1;
  }
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  ocp::OracleOptions off, on;
  off.verify = on.verify = false;
  off.limits = false;
  on.limits_tolerance = tolerance;
  const ocp::MinEnergyOracle free(robot, off), limited(robot, on);
  ocp::LimitCheckOptions fine;
  fine.samples_per_piece = 256;
  fine.min_samples = 4000;

  std::mt19937 rng(seed);
  const Eigen::VectorXd home = experiments::HomeConfiguration(robot);
  int free_converged = 0, free_violating = 0, free_violating_torque = 0,
      free_violating_velocity = 0, free_violating_position = 0;
  int converged_violating = 0, converged_with_active = 0, skipped_outer = 0;
  std::map<std::string, int> outcome;
  std::vector<double> time_free, time_limited;
  // The tasks whose unconstrained optimum exceeds a limit and whose constrained solve converged.
  std::vector<double> active_free, active_limited, active_ratio;
  double worst_converged_excess = 0.0;
  for (int k = 0; k < tasks; ++k) {
    const ocp::Task task = experiments::DrawNearHome(home, 0.2, 1.5, rng);
    const double t0 = ThreadCpuSeconds();
    const ocp::OracleSolution u = free.Solve(task);
    const double t1 = ThreadCpuSeconds();
    const ocp::OracleSolution c = limited.Solve(task);
    const double t2 = ThreadCpuSeconds();
    time_free.push_back(t1 - t0);
    time_limited.push_back(t2 - t1);
    bool free_violates = false;
    if (u.converged()) {
      ++free_converged;
      const ocp::LimitsReport r = ocp::CheckLimits(robot.model, *u.trajectory);
      free_violates = !r.feasible;
      if (!r.feasible) {
        ++free_violating;
        free_violating_torque += r.max_torque_ratio > 1.001;
        free_violating_velocity += r.max_velocity_ratio > 1.001;
        free_violating_position += r.max_position_violation_rad > 1e-3;
      }
    }
    ++outcome[ocp::ToString(c.status)];
    if (c.outer_iterations == 0) ++skipped_outer;
    if (c.converged()) {
      const ocp::LimitsReport r = ocp::CheckLimits(robot.model, *c.trajectory, fine);
      worst_converged_excess = std::max(worst_converged_excess, r.max_violation());
      if (!r.feasible) {
        ++converged_violating;
        std::printf("VIOLATION: task %d converged with excess %.3g\n", k, r.max_violation());
      }
      if (c.outer_iterations > 0) ++converged_with_active;
      if (free_violates) {
        active_free.push_back(t1 - t0);
        active_limited.push_back(t2 - t1);
        active_ratio.push_back((t2 - t1) / (t1 - t0));
      }
    }
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::printf("limits_sweep: %d UR5e tasks, seed %u, tf in [0.2, 1.5] s, limits_tolerance %g\n",
              tasks, seed, tolerance);
  std::printf(
      "unconstrained: %d converged, %d of them exceed a limit (torque %d, velocity %d, "
      "position %d)\n",
      free_converged, free_violating, free_violating_torque, free_violating_velocity,
      free_violating_position);
  std::printf("constrained:");
  for (const auto& [status, count] : outcome) std::printf(" %s %d", status.c_str(), count);
  std::printf(
      "\n  converged with active limits (outer loop run): %d; unconstrained optimum "
      "kept (no outer loop): %d\n",
      converged_with_active, skipped_outer);
  std::printf(
      "converged with a limit exceeded by > 0.1 %% (independent check, 256 samples per "
      "interval): %d (largest excess among converged: %.3g)\n",
      converged_violating, worst_converged_excess);
  std::printf(
      "median Solve CPU time (whole call, thread CPU), all tasks: unconstrained %.2f ms, "
      "constrained %.2f ms\n",
      1e3 * median(time_free), 1e3 * median(time_limited));
  std::printf(
      "  the %zu tasks with active limits solved within them: unconstrained %.2f ms, "
      "constrained %.2f ms; median per-task ratio %.2f\n",
      active_ratio.size(), 1e3 * median(active_free), 1e3 * median(active_limited),
      median(active_ratio));
  return converged_violating == 0 ? 0 : 3;
}
