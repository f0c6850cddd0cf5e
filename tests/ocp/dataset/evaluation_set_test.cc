// Evaluation sets (ocp/dataset/evaluation_set.h): inside and outside the training ranges of the
// pendulum and the UR5e (Cartesian) configs, deterministic for a seed and different for another,
// with the requirements, joint limits and reachability of the grid; invalid sets and sets that
// cannot be drawn are refused.
#include "ecotraj/ocp/dataset/evaluation_set.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "ecotraj/dynamics/rnea.h"
#include "tests/ocp/dataset/dataset_test_util.h"

namespace ecotraj::ocp {
namespace {

using namespace dataset_test;

bool OnAxis(double x, const std::vector<double>& values) {
  for (double v : values) {
    if (std::abs(x - v) < 1e-12) return true;
  }
  return false;
}

void ExpectEqualSets(const GridExpansion& a, const GridExpansion& b) {
  ASSERT_EQ(a.tasks.size(), b.tasks.size());
  for (size_t k = 0; k < a.tasks.size(); ++k) {
    EXPECT_EQ(a.tasks[k].task.tf, b.tasks[k].task.tf);
    EXPECT_EQ(a.tasks[k].task.q0, b.tasks[k].task.q0);
    EXPECT_EQ(a.tasks[k].task.qf, b.tasks[k].task.qf);
    EXPECT_EQ(a.tasks[k].start_coordinates, b.tasks[k].start_coordinates);
    EXPECT_EQ(a.tasks[k].goal_coordinates, b.tasks[k].goal_coordinates);
  }
}

bool SameSets(const GridExpansion& a, const GridExpansion& b) {
  if (a.tasks.size() != b.tasks.size()) return false;
  for (size_t k = 0; k < a.tasks.size(); ++k) {
    if (a.tasks[k].task.tf != b.tasks[k].task.tf || a.tasks[k].task.q0 != b.tasks[k].task.q0 ||
        a.tasks[k].task.qf != b.tasks[k].task.qf) {
      return false;
    }
  }
  return true;
}

// Checks an evaluation set of `config` against the training ranges.
void CheckEvaluationSet(const DatasetConfig& config, const dynamics::Robot& robot,
                        const EvaluationSetConfig& set, const GridExpansion& drawn) {
  ASSERT_EQ(static_cast<int>(drawn.tasks.size()), set.count);
  const size_t dims = config.start.size();
  for (size_t k = 0; k < drawn.tasks.size(); ++k) {
    SCOPED_TRACE(testing::Message() << (set.outside ? "outside" : "inside") << " task " << k);
    const GridTask& t = drawn.tasks[k];
    EXPECT_EQ(t.index, static_cast<int>(k));
    ASSERT_EQ(static_cast<size_t>(t.start_coordinates.size()), dims);
    ASSERT_EQ(static_cast<size_t>(t.goal_coordinates.size()), dims);
    const double tf = t.task.tf;
    EXPECT_GT(tf, 0.0);
    EXPECT_GE(tf, config.tf.lo - set.tf_margin);
    EXPECT_LE(tf, config.tf.hi + set.tf_margin);
    if (!set.outside) {
      EXPECT_FALSE(OnAxis(tf, config.tf.Values())) << "tf " << tf << " on the grid";
    }
    int outside = 0;
    for (size_t i = 0; i < dims; ++i) {
      for (int side = 0; side < 2; ++side) {
        const GridAxis& axis = side == 0 ? config.start[i] : config.goal[i];
        const double x = side == 0 ? t.start_coordinates(i) : t.goal_coordinates(i);
        const double lo = std::min(axis.lo, axis.hi), hi = std::max(axis.lo, axis.hi);
        EXPECT_GE(x, lo - set.margin) << "coordinate " << i;
        EXPECT_LE(x, hi + set.margin) << "coordinate " << i;
        if (x < lo || x > hi) ++outside;
        if (!set.outside) {
          EXPECT_FALSE(OnAxis(x, axis.Values()))
              << "coordinate " << i << " = " << x << " on the grid";
        }
      }
    }
    if (set.outside) {
      EXPECT_GE(outside, 1) << "no coordinate outside the training ranges";
    } else {
      EXPECT_EQ(outside, 0) << "a coordinate outside the training ranges";
    }
    for (const Requirement& r : config.requirements) {
      EXPECT_TRUE(r.Holds(t.start_coordinates, t.goal_coordinates)) << r.type;
    }
    if (!config.cartesian) {
      EXPECT_EQ(t.task.q0, t.start_coordinates);
      EXPECT_EQ(t.task.qf, t.goal_coordinates);
    } else {
      dynamics::Data data(robot.model);
      for (int side = 0; side < 2; ++side) {
        dynamics::ForwardKinematics(robot.model, data, side == 0 ? t.task.q0 : t.task.qf);
        const Eigen::Vector3d p = dynamics::ToolPose(robot.model, data).translation();
        EXPECT_LT((p - (side == 0 ? t.start_coordinates : t.goal_coordinates)).norm(), 1e-9);
      }
    }
    for (int i = 0; i < robot.model.nv(); ++i) {
      EXPECT_GE(t.task.q0(i), robot.model.limits[i].lower);
      EXPECT_LE(t.task.q0(i), robot.model.limits[i].upper);
      EXPECT_GE(t.task.qf(i), robot.model.limits[i].lower);
      EXPECT_LE(t.task.qf(i), robot.model.limits[i].upper);
    }
  }
}

TEST(EvaluationSet, EvaluationSetsInsideAndOutsideTheTrainingRanges) {
  for (const auto& [text, robot_name] :
       {std::pair<std::string, std::string>{PendulumConfigText(), "pendulum"},
        std::pair<std::string, std::string>{Ur5eConfigText(), "ur5e"}}) {
    SCOPED_TRACE(robot_name);
    const DatasetConfig config = ParseDatasetConfig(text, robot_name + "-eval.json");
    const dynamics::Robot& robot = RobotNamed(robot_name);
    ASSERT_GT(config.inside.count, 0);
    ASSERT_GT(config.outside.count, 0);
    ASSERT_FALSE(config.inside.outside);
    ASSERT_TRUE(config.outside.outside);
    for (const EvaluationSetConfig& set : {config.inside, config.outside}) {
      const GridExpansion a = DrawEvaluationSet(config, robot, set);
      CheckEvaluationSet(config, robot, set, a);
      // Deterministic for a seed ...
      ExpectEqualSets(a, DrawEvaluationSet(config, robot, set));
      // ... and different for another.
      EvaluationSetConfig reseeded = set;
      reseeded.seed = set.seed + 1000;
      const GridExpansion b = DrawEvaluationSet(config, robot, reseeded);
      CheckEvaluationSet(config, robot, reseeded, b);
      EXPECT_FALSE(SameSets(a, b)) << "seed " << set.seed << " and " << reseeded.seed;
    }
    // The inside and outside sets differ from each other too.
    EXPECT_FALSE(SameSets(DrawEvaluationSet(config, robot, config.inside),
                          DrawEvaluationSet(config, robot, config.outside)));
  }
}

TEST(EvaluationSet, InvalidAndImpossibleSetsAreRefused) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-eval.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  EvaluationSetConfig set = config.outside;
  set.margin = 0.0;
  ExpectDatasetError([&] { DrawEvaluationSet(config, robot, set); },
                     {"pendulum-eval.json", "outside set needs margin"});
  set = config.inside;
  set.count = -2;
  ExpectDatasetError([&] { DrawEvaluationSet(config, robot, set); }, {"count"});
  // Requirements no task inside the ranges satisfies: |qf - q0| > 10.
  const DatasetConfig impossible = ParseDatasetConfig(
      Replace(PendulumConfigText(), R"("value": "pi/16")", R"("value": 10)"), "impossible.json");
  ExpectDatasetError([&] { DrawEvaluationSet(impossible, robot, impossible.inside); },
                     {"impossible.json", "could only draw 0 of 20"});
  EXPECT_TRUE(DrawEvaluationSet(config, robot, EvaluationSetConfig{}).tasks.empty());
}

}  // namespace
}  // namespace ecotraj::ocp
