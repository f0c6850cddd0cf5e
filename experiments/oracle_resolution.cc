// How the oracle's solve time and energy change with resolution. For each robot, the same
// seeded random tasks (experiments/common/task_sampler.h) are solved at B-spline degree 3 and 5
// with 6, 12, 24 and 48 segments; the table gives the median solve time, the mean iteration count,
// the number converged, and the mean relative energy difference to the finest resolution.
//
//   ./build/experiments/oracle_resolution [--tasks N] [--robots pendulum,scara,ur5e]
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <vector>

#include "ecotraj/experiments/common/arguments.h"
#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/ocp/min_energy_problem.h"

using namespace ecotraj;

int main(int argc, char** argv) {
  int tasks_per_robot = 8;
  std::vector<std::string> robots = {"pendulum", "scara", "ur5e"};
  if (!experiments::ParseOptions(
          argc, argv,
          {{"--tasks", [&](const std::string& v) { tasks_per_robot = std::atoi(v.c_str()); }},
           {"--robots", [&](const std::string& v) { robots = experiments::SplitCommas(v); }}})) {
    std::cerr << "usage: oracle_resolution [--tasks N] [--robots a,b,c]\n";
    return 2;
  }
  if (tasks_per_robot < 1) {
    std::cerr << "error: --tasks must be >= 1\n";
    return 1;
  }
  const std::vector<int> degrees = {3, 5};
  const std::vector<int> segments = {6, 12, 24, 48};
  std::cout << "| robot | degree | segments | unknowns | median solve [ms] | mean iterations | "
               "converged | mean energy [J] | rel. diff. to finest |\n"
               "|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& name : robots) {
    const dynamics::Robot robot = dynamics::LoadRobot(name);
    experiments::TaskSampler sampler(robot, 7);
    std::vector<ocp::Task> tasks;
    for (int k = 0; k < tasks_per_robot; ++k) tasks.push_back(sampler.Next());
    // Reference: degree 5, finest resolution.
    ocp::OracleOptions reference_options;
    reference_options.segments = segments.back();
    reference_options.verify = false;
    std::vector<double> reference;
    for (const ocp::Task& t : tasks) {
      reference.push_back(ocp::MinEnergyOracle(robot, reference_options).Solve(t).energy.energy_j);
    }
    for (int degree : degrees) {
      for (int seg : segments) {
        ocp::OracleOptions options;
        options.degree = degree;
        options.segments = seg;
        options.verify = false;
        const ocp::MinEnergyOracle oracle(robot, options);
        std::vector<double> times;
        double iterations = 0, energy = 0, diff = 0;
        int converged = 0;
        for (size_t k = 0; k < tasks.size(); ++k) {
          const ocp::OracleSolution s = oracle.Solve(tasks[k]);
          times.push_back(s.solve_time_s);
          iterations += s.iterations;
          converged += s.converged() ? 1 : 0;
          energy += s.energy.energy_j;
          diff += std::abs(s.energy.energy_j - reference[k]) / std::abs(reference[k]);
        }
        std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());
        const double n = static_cast<double>(tasks.size());
        std::cout << "| " << name << " | " << degree << " | " << seg << " | "
                  << robot.model.nv() * (seg + degree - 4) << " | " << std::fixed
                  << std::setprecision(2) << times[times.size() / 2] * 1e3 << " | "
                  << std::setprecision(1) << iterations / n << " | " << converged << "/"
                  << tasks.size() << " | " << std::setprecision(5) << energy / n << " | "
                  << std::scientific << std::setprecision(2) << diff / n << std::defaultfloat
                  << " |\n";
      }
    }
  }
  return 0;
}
