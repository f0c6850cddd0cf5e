// OracleWorkspace: a problem kept between solves gives the solves a fresh problem gives, for
// cold starts, warm starts and the constrained (limits) path, and rebuilds itself for an oracle
// of another resolution or robot.
#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::ocp {
namespace {

// The kept problem evaluates the same residuals in the same order: the same iterates.
void ExpectSameSolution(const OracleSolution& fresh, const OracleSolution& kept) {
  EXPECT_EQ(ToString(kept.status), std::string(ToString(fresh.status))) << kept.message;
  EXPECT_EQ(kept.iterations, fresh.iterations);
  EXPECT_EQ(kept.outer_iterations, fresh.outer_iterations);
  ASSERT_TRUE(kept.trajectory && fresh.trajectory);
  const Eigen::MatrixXd a = fresh.trajectory->FreeCoefficients();
  const Eigen::MatrixXd b = kept.trajectory->FreeCoefficients();
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.cols(), b.cols());
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, a.cwiseAbs().maxCoeff()));
  EXPECT_NEAR(kept.final_cost, fresh.final_cost, 1e-12 * std::max(1.0, fresh.final_cost));
  EXPECT_NEAR(kept.energy.energy_j, fresh.energy.energy_j,
              1e-12 * std::max(1.0, std::abs(fresh.energy.energy_j)));
}

class OracleWorkspaceTest : public testing::TestWithParam<const char*> {};

TEST_P(OracleWorkspaceTest, KeptProblemGivesTheFreshSolvesColdAndWarm) {
  const dynamics::Robot robot = dynamics::LoadRobot(GetParam());
  experiments::TaskSampler sampler(robot, 11);
  OracleOptions options;
  options.verify = false;
  const MinEnergyOracle oracle(robot, options);
  OracleWorkspace workspace;
  EXPECT_EQ(workspace.builds(), 0);
  const int tasks = std::string(GetParam()) == "ur5e" ? 4 : 10;
  for (int k = 0; k < tasks; ++k) {
    SCOPED_TRACE(testing::Message() << GetParam() << " task " << k);
    const Task task = sampler.Next();
    const OracleSolution fresh = oracle.Solve(task);
    const OracleSolution kept = oracle.Solve(task, &workspace);
    ExpectSameSolution(fresh, kept);
    // A warm start: any trajectory of the task; here half the optimum's residual.
    ResidualSplineTrajectory start = *fresh.trajectory;
    start.SetFreeCoefficients(0.5 * fresh.trajectory->FreeCoefficients());
    ExpectSameSolution(oracle.Solve(task, start), oracle.Solve(task, start, &workspace));
  }
  EXPECT_EQ(workspace.builds(), 1);  // built once, re-targeted to every task
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, OracleWorkspaceTest,
                         testing::Values("pendulum", "scara", "ur5e"));

TEST(OracleWorkspace, RebuildsForAnotherResolutionOrRobotAndStaysCorrect) {
  const dynamics::Robot pendulum = dynamics::LoadRobot("pendulum");
  const dynamics::Robot scara = dynamics::LoadRobot("scara");
  OracleOptions fine, coarse;
  fine.verify = coarse.verify = false;
  coarse.segments = fine.segments / 2;
  const MinEnergyOracle pendulum_fine(pendulum, fine), pendulum_coarse(pendulum, coarse);
  const MinEnergyOracle scara_fine(scara, fine);
  experiments::TaskSampler pendulum_tasks(pendulum, 3), scara_tasks(scara, 3);
  OracleWorkspace workspace;
  int expected_builds = 0;
  for (int round = 0; round < 2; ++round) {
    for (const MinEnergyOracle* oracle : {&pendulum_fine, &pendulum_coarse, &scara_fine}) {
      const Task task = &oracle->robot() == &scara ? scara_tasks.Next() : pendulum_tasks.Next();
      ExpectSameSolution(oracle->Solve(task), oracle->Solve(task, &workspace));
      EXPECT_EQ(workspace.builds(), ++expected_builds);  // each switch rebuilds it
    }
  }
  // Oracles of one robot and resolution share it whatever their other options.
  OracleOptions loose = fine;
  loose.function_tolerance *= 10.0;
  loose.limits = false;
  const MinEnergyOracle pendulum_loose(pendulum, loose);
  const Task task = pendulum_tasks.Next();
  ExpectSameSolution(pendulum_fine.Solve(task), pendulum_fine.Solve(task, &workspace));
  ExpectSameSolution(pendulum_loose.Solve(task), pendulum_loose.Solve(task, &workspace));
  EXPECT_EQ(workspace.builds(), expected_builds + 1);
  // Moved, it keeps its problem.
  OracleWorkspace moved = std::move(workspace);
  ExpectSameSolution(pendulum_fine.Solve(task), pendulum_fine.Solve(task, &moved));
  EXPECT_EQ(moved.builds(), expected_builds + 1);
}

TEST(OracleWorkspace, OneWorkspacePerThreadSharesTheOracle) {
  // Two threads, one const oracle, a workspace each: every solve as the serial fresh one.
  const dynamics::Robot robot = dynamics::LoadRobot("scara");
  OracleOptions options;
  options.verify = false;
  const MinEnergyOracle oracle(robot, options);
  experiments::TaskSampler sampler(robot, 21);
  std::vector<Task> tasks;
  for (int k = 0; k < 12; ++k) tasks.push_back(sampler.Next());
  std::vector<OracleSolution> serial, parallel(tasks.size());
  for (const Task& t : tasks) serial.push_back(oracle.Solve(t));
  std::vector<std::thread> threads;
  for (int w = 0; w < 2; ++w) {
    threads.emplace_back([&, w] {
      OracleWorkspace workspace;
      for (size_t k = w; k < tasks.size(); k += 2) parallel[k] = oracle.Solve(tasks[k], &workspace);
    });
  }
  for (std::thread& t : threads) t.join();
  for (size_t k = 0; k < tasks.size(); ++k) {
    SCOPED_TRACE(testing::Message() << "task " << k);
    ExpectSameSolution(serial[k], parallel[k]);
  }
}

TEST(OracleWorkspace, ActiveLimitsSolveTheSameWithAKeptProblem) {
  // A UR5e whose torque limits are 0.9 of the unconstrained optimum's peak on each task: the
  // augmented-Lagrangian path runs after the kept problem's unconstrained solve. An oracle
  // without limits of the same resolution and model shares the workspace.
  dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  experiments::TaskSampler sampler(robot, 5);
  OracleOptions options, off;
  options.verify = off.verify = false;
  off.limits = false;
  const MinEnergyOracle oracle(robot, options), free(robot, off);
  const std::vector<dynamics::JointLimits> shipped = robot.model.limits;
  OracleWorkspace workspace;
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE(testing::Message() << "task " << k);
    robot.model.limits = shipped;
    const Task task = sampler.Next();
    const OracleSolution unconstrained = free.Solve(task);
    ExpectSameSolution(unconstrained, free.Solve(task, &workspace));
    const double peak = CheckLimits(robot.model, *unconstrained.trajectory).max_torque_ratio;
    ASSERT_GT(peak, 0.0);
    for (dynamics::JointLimits& l : robot.model.limits) l.effort *= 0.9 * peak;
    const OracleSolution fresh = oracle.Solve(task);
    EXPECT_GT(fresh.outer_iterations, 0);
    ExpectSameSolution(fresh, oracle.Solve(task, &workspace));
  }
  EXPECT_EQ(workspace.builds(), 1);
}

}  // namespace
}  // namespace ecotraj::ocp
