// The oracle's optima on seeded tasks, held to reference energies: the 16 tasks per shipped
// robot of experiments/benchmarks/oracle_benchmark (TaskSampler seed 42) with the default
// options, and 24 short, fast UR5e tasks near the training home (seed 7, tf in [0.5, 0.9] s, as
// BM_OracleLimits draws them) solved with limits off and on (none breaks a shipped limit: the
// limits-on solves show the limits leave feasible optima alone;
// tests/ocp/oracle_workspace_test.cc drives the constrained path). The
// references are the energies of the oracle as first released (dense problem set-up per solve,
// SPARSE_NORMAL_CHOLESKY for the UR5e); a change to the solver's machinery must find the same
// optima, within 1e-6 relative. ECOTRAJ_PRINT_REFERENCES=1 prints the table instead.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::ocp {
namespace {

struct Reference {
  const char* status;
  double energy_j;
};

#include "tests/ocp/oracle_references.inc"

bool Printing() {
  const char* p = std::getenv("ECOTRAJ_PRINT_REFERENCES");
  return p != nullptr && std::string(p) == "1";
}

void Check(const char* label, const std::vector<OracleSolution>& solutions,
           const Reference* reference, size_t count) {
  if (Printing()) {
    std::printf("const Reference k%s[] = {\n", label);
    for (const OracleSolution& s : solutions) {
      std::printf("    {\"%s\", %.17g},\n", ToString(s.status), s.energy.energy_j);
    }
    std::printf("};\n");
    return;
  }
  ASSERT_EQ(solutions.size(), count);
  for (size_t k = 0; k < count; ++k) {
    SCOPED_TRACE(testing::Message() << label << " task " << k);
    const OracleSolution& s = solutions[k];
    EXPECT_STREQ(ToString(s.status), reference[k].status) << s.message;
    EXPECT_NEAR(s.energy.energy_j, reference[k].energy_j,
                1e-6 * std::max(1.0, std::abs(reference[k].energy_j)));
  }
}

class OracleRegression : public testing::TestWithParam<const char*> {};

TEST_P(OracleRegression, BenchmarkTasksKeepTheirOptima) {
  const std::string name = GetParam();
  const dynamics::Robot robot = dynamics::LoadRobot(name);
  experiments::TaskSampler sampler(robot, 42);
  OracleOptions options;
  options.verify = false;
  const MinEnergyOracle oracle(robot, options);
  std::vector<OracleSolution> solutions;
  for (int k = 0; k < 16; ++k) solutions.push_back(oracle.Solve(sampler.Next()));
  const Reference* reference = name == "pendulum" ? kPendulum : name == "scara" ? kScara : kUr5e;
  Check(name == "pendulum" ? "Pendulum"
        : name == "scara"  ? "Scara"
                           : "Ur5e",
        solutions, reference, 16);
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, OracleRegression,
                         testing::Values("pendulum", "scara", "ur5e"));

TEST(OracleRegressionLimits, FastUr5eTasksKeepTheirOptimaWithAndWithoutLimits) {
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  std::mt19937 rng(7);
  Eigen::VectorXd home(6);
  for (int i = 0; i < 6; ++i) home(i) = experiments::kUr5eHome[i];
  OracleOptions off, on;
  off.verify = on.verify = false;
  off.limits = false;
  const MinEnergyOracle free(robot, off), limited(robot, on);
  std::vector<OracleSolution> unconstrained, constrained;
  for (int k = 0; k < 24; ++k) {
    const Task task = experiments::DrawNearHome(home, 0.5, 0.9, rng);
    unconstrained.push_back(free.Solve(task));
    constrained.push_back(limited.Solve(task));
  }
  Check("Ur5eFastFree", unconstrained, kUr5eFastFree, 24);
  Check("Ur5eFastLimited", constrained, kUr5eFastLimited, 24);
}

}  // namespace
}  // namespace ecotraj::ocp
