// The IPOPT peer (ocp/ipopt/ipopt_oracle.h) against the oracle (ocp/min_energy_problem.h) on the
// benchmark's seeded tasks (experiments/common/task_sampler.h, the paper's training ranges, seed
// 42 as oracle_benchmark): per robot, how far the two verified optima agree in energy, and how
// long each takes.
//
// For every task: the oracle (default options), IPOPT from the cubic prior ("cold") and IPOPT
// warm-started from the oracle's solution ("warm"), all with verification and limits on. The
// agreement |E_ipopt - E_oracle| / |E_oracle| is over the tasks where both cold solves are
// converged (verified); every disagreement above 0.1 % is printed with both energies. Times are
// the wall time of the whole Solve call without the CVODES verification (verification runs
// after the timer, as OracleSolution::solve_time_s counts it) and the thread CPU time of the
// whole call.
//
//   ./build/experiments/ipopt_crosscheck [--tasks 16] [--intervals 100] [--grading 0.5]
//       [--hessian exact|limited-memory|both] [--robots pendulum,scara,ur5e]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/ocp/ipopt/ipopt_oracle.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace {

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// The q-quantile (0..1) by the nearest-rank rule; NaN for an empty list.
double Quantile(std::vector<double> x, double q) {
  if (x.empty()) return std::nan("");
  std::sort(x.begin(), x.end());
  const size_t rank = static_cast<size_t>(std::ceil(q * x.size()));
  return x[std::min(x.size() - 1, rank == 0 ? 0 : rank - 1)];
}

struct Times {
  std::vector<double> wall, cpu;
  std::vector<int> iterations;
  int converged = 0;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace ecotraj;
  int tasks = 16;
  int intervals = 100;
  double grading = ocp::IpoptOptions{}.grading;
  std::string hessians = "both";
  std::string robots = "pendulum,scara,ur5e";
  for (int a = 1; a < argc; ++a) {
    const bool has_value = a + 1 < argc;
    if (std::strcmp(argv[a], "--tasks") == 0 && has_value) {
      tasks = std::atoi(argv[++a]);
    } else if (std::strcmp(argv[a], "--intervals") == 0 && has_value) {
      intervals = std::atoi(argv[++a]);
    } else if (std::strcmp(argv[a], "--grading") == 0 && has_value) {
      grading = std::atof(argv[++a]);
    } else if (std::strcmp(argv[a], "--hessian") == 0 && has_value) {
      hessians = argv[++a];
    } else if (std::strcmp(argv[a], "--robots") == 0 && has_value) {
      robots = argv[++a];
    } else {
      std::fprintf(stderr,
                   "usage: ipopt_crosscheck [--tasks N] [--intervals N] [--grading A] "
                   "[--hessian exact|limited-memory|both] [--robots a,b]\n");
      return 2;
    }
  }
  if (tasks < 1 || intervals < 2 || !(grading >= 0.0 && grading < 1.0) ||
      (hessians != "exact" && hessians != "limited-memory" && hessians != "both")) {
    std::fprintf(stderr,
                 "error: --tasks >= 1, --intervals >= 2, --grading in [0, 1), --hessian exact|"
                 "limited-memory|both\n");
    return 2;
  }
  if (!ocp::IpoptAvailable()) {
    std::fprintf(stderr, "error: this ecotraj was built without IPOPT\n");
    return 1;
  }
  std::vector<ocp::IpoptOptions::Hessian> modes;
  if (hessians != "limited-memory") modes.push_back(ocp::IpoptOptions::Hessian::kExact);
  if (hessians != "exact") modes.push_back(ocp::IpoptOptions::Hessian::kLimitedMemory);

  std::printf(
      "IPOPT %s (MUMPS), N = %d intervals, grading %.2f, %d seeded tasks per robot (seed 42)\n",
      ocp::IpoptVersion().c_str(), intervals, grading, tasks);
  std::stringstream names(robots);
  for (std::string name; std::getline(names, name, ',');) {
    const dynamics::Robot robot = dynamics::LoadRobot(name);
    experiments::TaskSampler sampler(robot, 42);
    std::vector<ocp::Task> set;
    for (int k = 0; k < tasks; ++k) set.push_back(sampler.Next());

    const ocp::MinEnergyOracle oracle(robot);
    Times oracle_times;
    std::vector<ocp::OracleSolution> oracle_solutions;
    for (const ocp::Task& task : set) {
      const double c0 = ThreadCpuSeconds();
      ocp::OracleSolution s = oracle.Solve(task);
      oracle_times.cpu.push_back(ThreadCpuSeconds() - c0);
      oracle_times.wall.push_back(s.solve_time_s);
      oracle_times.iterations.push_back(s.iterations);
      oracle_times.converged += s.converged();
      oracle_solutions.push_back(std::move(s));
    }
    std::printf("\n%s: oracle converged %d/%d, median %.2f ms wall (p95 %.2f), %.2f ms CPU\n",
                name.c_str(), oracle_times.converged, tasks, 1e3 * Quantile(oracle_times.wall, 0.5),
                1e3 * Quantile(oracle_times.wall, 0.95), 1e3 * Quantile(oracle_times.cpu, 0.5));
    std::printf("  %-15s %-5s %9s %11s %11s %9s %9s %9s %7s %9s %9s\n", "hessian", "start",
                "converged", "max|dE|/E", "med|dE|/E", "med ms", "p95 ms", "CPU ms", "iters",
                "x oracle", "x CPU");
    for (const ocp::IpoptOptions::Hessian mode : modes) {
      ocp::IpoptOptions options;
      options.intervals = intervals;
      options.grading = grading;
      options.hessian = mode;
      const ocp::IpoptOracle peer(robot, options);
      for (const bool warm : {false, true}) {
        Times t;
        std::vector<double> agreement;
        std::vector<std::string> disagreements;
        for (size_t k = 0; k < set.size(); ++k) {
          const ocp::OracleSolution& o = oracle_solutions[k];
          if (warm && !o.trajectory) continue;
          const double c0 = ThreadCpuSeconds();
          const ocp::OracleSolution s =
              warm ? peer.Solve(set[k], *o.trajectory) : peer.Solve(set[k]);
          t.cpu.push_back(ThreadCpuSeconds() - c0);
          t.wall.push_back(s.solve_time_s);
          t.iterations.push_back(s.iterations);
          t.converged += s.converged();
          if (!s.converged() || !o.converged()) {
            if (!s.converged()) {
              char line[512];
              std::snprintf(line, sizeof line, "    task %zu: IPOPT %s (%s)", k,
                            ocp::ToString(s.status), s.message.c_str());
              disagreements.push_back(line);
            }
            continue;
          }
          const double d =
              std::abs(s.energy.energy_j - o.energy.energy_j) / std::abs(o.energy.energy_j);
          agreement.push_back(d);
          if (d > 1e-3) {
            char line[512];
            std::snprintf(line, sizeof line,
                          "    task %zu: IPOPT %.9g J, oracle %.9g J (|dE|/E = %.2e)", k,
                          s.energy.energy_j, o.energy.energy_j, d);
            disagreements.push_back(line);
          }
        }
        std::vector<double> iters(t.iterations.begin(), t.iterations.end());
        const double med = Quantile(t.wall, 0.5), cpu = Quantile(t.cpu, 0.5);
        std::printf("  %-15s %-5s %5d/%-3zu %11.2e %11.2e %9.1f %9.1f %9.1f %7.0f %9.0f %9.0f\n",
                    ocp::ToString(mode), warm ? "warm" : "cold", t.converged, t.wall.size(),
                    agreement.empty() ? std::nan("")
                                      : *std::max_element(agreement.begin(), agreement.end()),
                    Quantile(agreement, 0.5), 1e3 * med, 1e3 * Quantile(t.wall, 0.95), 1e3 * cpu,
                    Quantile(iters, 0.5), med / Quantile(oracle_times.wall, 0.5),
                    cpu / Quantile(oracle_times.cpu, 0.5));
        for (const std::string& line : disagreements) std::printf("%s\n", line.c_str());
      }
    }
  }
  return 0;
}
