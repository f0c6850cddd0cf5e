// The limits stage of `ecotraj reproduce` (stages.h) on a tiny pendulum chain with --quick, on a
// pendulum with a tighter velocity limit: the dataset and training stages make the NN model, then
// the stage writes results/limits.{csv,md} with its columns and three rows (sets "box", "wide" and
// "fast"), prints the same table, and on each row its counts and rates agree with each other (rates
// in [0, 1] and equal to their counts' ratios, the constrained outcomes add up to the tasks,
// repairs only of violating plans) and with the quick task count.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ecotraj/experiments/reproduce/context.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "tests/common/files.h"
#include "tests/common/tables.h"

namespace ecotraj::experiments::reproduce {
namespace {

namespace fs = std::filesystem;

// The shipped pendulum with a 30 N m effort limit instead of 100: its training tasks (tf >= 1 s)
// stay within it, the stage's faster ones (tf from 0.5 s) need more.
constexpr const char* kUrdf = R"(<?xml version="1.0"?>
<robot name="pendulum">
  <link name="world"/>
  <joint name="joint" type="continuous">
    <parent link="world"/>
    <child link="pole"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="30" velocity="3"/>
  </joint>
  <link name="pole">
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="2.9969418960244645"/>
      <inertia ixx="0.2507645259938839" ixy="0" ixz="0" iyy="0.2507645259938839" iyz="0" izz="0.001"/>
    </inertial>
  </link>
</robot>)";
constexpr const char* kActuators = R"({"format": "ecotraj-actuators", "version": 1,
  "gravity_m_s2": [0, 0, -9.81], "joints": {"joint": {"r": 1.0, "viscous_friction_nms": 0.1}}})";

// The reproduce test's tiny pendulum config on that robot: 12 grid trajectories, 4 tasks per
// evaluation set.
constexpr const char* kConfig = R"({
    "format": "ecotraj-dataset-config", "version": 1, "system": "pendulum",
    "robot": "./pendulum30.urdf",
    "sample_rate_hz": 20, "tf_s": {"range": [1.0, 1.5], "samples": 2}, "space": "joint",
    "start": [{"range": ["-pi/4", "pi/4"], "samples": 3}],
    "goal": [{"range": ["-pi/4", "pi/4"], "samples": 3}],
    "requirements": [{"type": "not_equal", "index": 0}],
    "evaluation": {"inside": {"count": 4, "seed": 1},
                   "outside": {"count": 4, "seed": 2, "margin": "pi/4", "tf_margin_s": 0.25}}})";
constexpr int kQuickTasks = 20;

// `share` is part / whole (0 for no whole) and lies in [0, 1].
void ExpectShare(double share, double part, double whole, const std::string& what) {
  EXPECT_GE(share, 0.0) << what;
  EXPECT_LE(share, 1.0) << what;
  EXPECT_NEAR(share, whole > 0 ? part / whole : 0.0, 1e-12) << what;
}

// The counts and rates of row `row` of the limits table agree with each other and with the quick
// task count.
void ExpectRowHoldsTogether(const test::TextTable& t, size_t row) {
  auto n = [&](const std::string& column) { return t.Number(row, column); };
  const double tasks = n("tasks"), free_converged = n("unconstrained_converged");
  EXPECT_EQ(tasks, kQuickTasks);
  EXPECT_GE(free_converged, 0);
  EXPECT_LE(free_converged, tasks);
  // Shares of the converged unconstrained optima: a violating optimum exceeds at least one kind
  // of limit, so no kind's share is above the violating share and their sum is not below it.
  const double violating = n("violating_share") * free_converged;
  EXPECT_NEAR(violating, std::round(violating), 1e-9);
  ExpectShare(n("violating_share"), std::round(violating), free_converged, "violating_share");
  double most = 0, sum = 0;
  for (const std::string kind : {"torque_share", "velocity_share", "position_share"}) {
    const double share = n(kind);
    EXPECT_GE(share, 0.0) << kind;
    EXPECT_LE(share, n("violating_share")) << kind;
    const double count = share * free_converged;
    EXPECT_NEAR(count, std::round(count), 1e-9) << kind;
    most = std::max(most, share);
    sum += share;
  }
  if (violating > 0) {
    EXPECT_GT(most, 0.0);
  }
  EXPECT_GE(sum, n("violating_share") - 1e-12);
  // The largest ratios of the converged unconstrained optima: above 1 (beyond the tolerance) for
  // a kind exactly when some optimum exceeds it.
  for (const auto& [peak, kind] :
       {std::pair<std::string, std::string>{"peak_torque_ratio", "torque_share"},
        {"peak_velocity_ratio", "velocity_share"}}) {
    EXPECT_GE(n(peak), 0.0) << peak;
    EXPECT_EQ(n(peak) > 1.001, n(kind) > 0) << peak;
  }

  EXPECT_EQ(n("constrained_converged") + n("constrained_infeasible") + n("constrained_other"),
            tasks);
  // Feasibility's cost is measured on the violating tasks whose constrained solve converged.
  const double cost_tasks = n("cost_tasks");
  EXPECT_LE(cost_tasks, std::round(violating));
  EXPECT_LE(cost_tasks, n("constrained_converged"));
  for (const std::string column : {"cost_median_%", "cost_mean_%"}) {
    if (cost_tasks > 0) {
      EXPECT_TRUE(std::isfinite(n(column))) << column;
      EXPECT_GE(n(column), 0.0) << column;  // % extra energy: the limits only add to it
    } else {
      EXPECT_EQ(t.Cell(row, column), "") << column;
    }
  }

  const double planned = n("planned"), plan_violating = n("plan_violating"),
               repaired = n("repaired");
  EXPECT_LE(planned, tasks);
  EXPECT_LE(plan_violating, planned);
  EXPECT_LE(repaired, plan_violating);
  EXPECT_GE(repaired, 0);
  ExpectShare(n("plan_violation_rate"), plan_violating, planned, "plan_violation_rate");
  ExpectShare(n("repair_rate"), repaired, plan_violating, "repair_rate");
  if (plan_violating > 0) {
    EXPECT_GT(n("repair_median_ms"), 0.0);
    EXPECT_GE(n("repair_p95_ms"), n("repair_median_ms"));
  } else {
    EXPECT_EQ(t.Cell(row, "repair_median_ms"), "");
    EXPECT_EQ(t.Cell(row, "repair_p95_ms"), "");
  }
}

TEST(LimitsStage, TinyPendulumTableHoldsTogether) {
  const test::TempDir dir("limits_stage_test");
  fs::create_directories(dir.path() / "configs");
  test::WriteBytes(dir.path() / "configs" / "pendulum.json", kConfig);
  test::WriteBytes(dir.path() / "configs" / "pendulum30.urdf", kUrdf);
  test::WriteBytes(dir.path() / "configs" / "pendulum30.actuators.json", kActuators);
  ReproduceOptions options;
  options.out = (dir.path() / "out").string();
  options.config_dir = (dir.path() / "configs").string();
  options.quick = true;
  std::ostringstream out, log;
  Context context("pendulum", options, out, log);
  ASSERT_TRUE(DatasetStage(context)) << log.str();
  TrainingStage(&context);
  context.ReadEvaluationTasks();
  LimitsStage(context);

  const fs::path results = dir.path() / "out" / "pendulum" / "results";
  const test::TextTable t = test::ReadCsvFile(results / "limits.csv");
  const std::vector<std::string> columns = {"set",
                                            "tasks",
                                            "unconstrained_converged",
                                            "violating_share",
                                            "torque_share",
                                            "velocity_share",
                                            "position_share",
                                            "peak_torque_ratio",
                                            "peak_velocity_ratio",
                                            "constrained_converged",
                                            "constrained_infeasible",
                                            "constrained_other",
                                            "cost_tasks",
                                            "cost_median_%",
                                            "cost_mean_%",
                                            "planned",
                                            "plan_violating",
                                            "plan_violation_rate",
                                            "repaired",
                                            "repair_rate",
                                            "repair_median_ms",
                                            "repair_p95_ms"};
  ASSERT_EQ(t.header, columns);
  ASSERT_EQ(t.num_rows(), 3u);
  EXPECT_EQ(t.Cell(0, "set"), "box");
  EXPECT_EQ(t.Cell(1, "set"), "wide");
  EXPECT_EQ(t.Cell(2, "set"), "fast");
  const std::string md = test::ReadBytes(results / "limits.md");
  EXPECT_EQ(test::ParseMarkdownTable(md).header, columns);
  EXPECT_NE(out.str().find(md), std::string::npos) << "limits.md was not printed";
  // The pendulum's effort limit binds on some task of the sets, so feasibility's cost is
  // measured somewhere.
  EXPECT_GT(t.Number(0, "cost_tasks") + t.Number(1, "cost_tasks") + t.Number(2, "cost_tasks"), 0);

  for (size_t row = 0; row < t.num_rows(); ++row) {
    SCOPED_TRACE("set " + t.Cell(row, "set"));
    ExpectRowHoldsTogether(t, row);
  }

  // Each set's progress ends at the task count.
  const std::string text = log.str();
  for (const std::string set : {"box", "wide", "fast"}) {
    const size_t last = text.rfind("pendulum limits (" + set + ")");
    ASSERT_NE(last, std::string::npos) << text;
    std::smatch count;
    const std::string rest = text.substr(last);
    ASSERT_TRUE(std::regex_search(rest, count, std::regex("(\\d+)/(\\d+)"))) << rest;
    EXPECT_EQ(count[1], std::to_string(kQuickTasks)) << set;
    EXPECT_EQ(count[2], std::to_string(kQuickTasks)) << set;
  }
}

}  // namespace
}  // namespace ecotraj::experiments::reproduce
