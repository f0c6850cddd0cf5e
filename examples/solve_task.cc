// Solves one fixed-time, rest-to-rest task on a shipped robot with the minimum-energy oracle and
// prints the energy against the cubic prior's and the simulation check.
//   solve_task [ROBOT]   (default ur5e)
#include <cstdio>
#include <exception>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/min_energy_problem.h"

int main(int argc, char** argv) {
  try {
    const std::string name = argc > 1 ? argv[1] : "ur5e";
    const ecotraj::dynamics::Robot robot = ecotraj::dynamics::LoadRobot(name);
    const int n = robot.model.nv();

    ecotraj::ocp::Task task;
    task.q0 = Eigen::VectorXd::Constant(n, -0.4);
    task.qf = Eigen::VectorXd::Constant(n, 0.6);
    task.tf = 2.5;

    const ecotraj::ocp::MinEnergyOracle oracle(robot);
    const ecotraj::ocp::OracleSolution s = oracle.Solve(task);
    std::printf("%s: %s after %d iterations in %.2f ms\n", robot.name.c_str(),
                ecotraj::ocp::ToString(s.status), s.iterations, 1e3 * s.solve_time_s);
    std::printf("energy %.4f J, cubic prior %.4f J, saving %.1f %%\n", s.energy.energy_j,
                s.prior_energy.energy_j, 100.0 * s.saving());
    std::printf("simulation: terminal error %.2e rad, energy %.4f J\n",
                s.verification.terminal_position_error, s.verification.energy_j);

    // The trajectory at any time: q, v, a.
    Eigen::VectorXd q(n), v(n), a(n);
    s.trajectory->Evaluate(0.5 * task.tf, q, v, a);
    std::printf("q(tf/2) =");
    for (int i = 0; i < n; ++i) std::printf(" %.4f", q(i));
    std::printf("\n");
    return s.converged() ? 0 : 3;
  } catch (const std::exception& e) {  // ecotraj::Error: the message names the problem
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
