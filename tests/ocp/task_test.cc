// CheckTask: valid tasks pass; wrong sizes, non-finite values, bad durations and configurations
// outside the joint limits are refused with a message naming the problem, and it never throws.
// JointsWithShorterGoal / ShorterGoalWarning: joints turned the long way round although a
// 2pi-equivalent goal within their limits is nearer.
#include "ecotraj/ocp/task.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"

namespace ecotraj::ocp {
namespace {

const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

Eigen::VectorXd Home() {
  Eigen::VectorXd q(6);
  q << 0.0, -1.57, 1.57, -1.57, -1.57, 0.0;
  return q;
}

Task ValidUr5eTask() {
  Task task;
  task.q0 = Home();
  task.qf = Home() + Eigen::VectorXd::Constant(6, 0.5);
  task.tf = 2.5;
  return task;
}

class CheckTaskTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ur5e_ = new dynamics::Robot(dynamics::LoadRobot("ur5e")); }
  static void TearDownTestSuite() {
    delete ur5e_;
    ur5e_ = nullptr;
  }
  const dynamics::Model& model() const { return ur5e_->model; }

  /// Expects refusal with a message containing every needle.
  void ExpectRefused(const Task& task, std::initializer_list<const char*> needles) const {
    std::string error;
    bool ok = true;
    ASSERT_NO_THROW(ok = CheckTask(model(), task, &error));
    EXPECT_FALSE(ok);
    for (const char* needle : needles) {
      EXPECT_NE(error.find(needle), std::string::npos)
          << "message '" << error << "' lacks '" << needle << "'";
    }
    // A null error pointer is allowed and gives the same verdict.
    bool ok_null = true;
    ASSERT_NO_THROW(ok_null = CheckTask(model(), task, nullptr));
    EXPECT_FALSE(ok_null);
  }

  static dynamics::Robot* ur5e_;
};

dynamics::Robot* CheckTaskTest::ur5e_ = nullptr;

TEST_F(CheckTaskTest, AcceptsValidTasks) {
  ASSERT_EQ(model().nv(), 6);
  ASSERT_EQ(model().joint_names[2], "elbow_joint");
  std::string error = "untouched";
  EXPECT_TRUE(CheckTask(model(), ValidUr5eTask(), &error)) << error;
  EXPECT_TRUE(CheckTask(model(), ValidUr5eTask(), nullptr));

  // The limits are inclusive: elbow_joint exactly at +-pi.
  Task at_limits = ValidUr5eTask();
  at_limits.q0(2) = model().limits[2].upper;
  at_limits.qf(2) = model().limits[2].lower;
  EXPECT_TRUE(CheckTask(model(), at_limits, &error)) << error;

  // Zero motion is a valid task.
  Task still = ValidUr5eTask();
  still.qf = still.q0;
  EXPECT_TRUE(CheckTask(model(), still, &error)) << error;

  // A continuous joint (pendulum) has no position limit.
  const dynamics::Robot pendulum = dynamics::LoadRobot("pendulum");
  Task far;
  far.q0 = Eigen::VectorXd::Constant(1, -100.0);
  far.qf = Eigen::VectorXd::Constant(1, 250.0);
  far.tf = 1e-3;
  EXPECT_TRUE(CheckTask(pendulum.model, far, &error)) << error;
}

TEST_F(CheckTaskTest, RefusesWrongSizes) {
  Task task = ValidUr5eTask();
  task.q0 = Eigen::VectorXd::Zero(5);
  ExpectRefused(task, {"q0 has 5 entries, the ur5e has 6 joints"});
  task = ValidUr5eTask();
  task.qf = Eigen::VectorXd::Zero(7);
  ExpectRefused(task, {"qf has 7 entries, the ur5e has 6 joints"});
  task = ValidUr5eTask();
  task.q0 = Eigen::VectorXd::Zero(1);
  ExpectRefused(task, {"q0 has 1 entry, the ur5e has 6 joints"});
  task = ValidUr5eTask();
  task.qf = Eigen::VectorXd();
  ExpectRefused(task, {"qf has 0 entries"});

  const dynamics::Robot pendulum = dynamics::LoadRobot("pendulum");
  Task two;
  two.q0 = Eigen::VectorXd::Zero(2);
  two.qf = Eigen::VectorXd::Zero(2);
  two.tf = 1.0;
  std::string error;
  EXPECT_FALSE(CheckTask(pendulum.model, two, &error));
  EXPECT_NE(error.find("q0 has 2 entries, the pendulum has 1 joint"), std::string::npos) << error;
}

TEST_F(CheckTaskTest, RefusesNonFiniteConfigurations) {
  for (double bad : {kNan, kInf, -kInf}) {
    for (int i : {0, 2, 5}) {
      SCOPED_TRACE(testing::Message() << "value " << bad << " joint " << i);
      Task task = ValidUr5eTask();
      task.q0(i) = bad;
      const std::string q0_index = "q0[" + std::to_string(i) + "]";
      ExpectRefused(task, {q0_index.c_str(), "is not finite"});
      task = ValidUr5eTask();
      task.qf(i) = bad;
      const std::string qf_index = "qf[" + std::to_string(i) + "]";
      ExpectRefused(task, {qf_index.c_str(), "is not finite"});
    }
  }
}

TEST_F(CheckTaskTest, RefusesBadDurations) {
  for (double tf : {0.0, -0.0, -1.0, -1e-300, kNan, kInf, -kInf}) {
    SCOPED_TRACE(testing::Message() << "tf " << tf);
    Task task = ValidUr5eTask();
    task.tf = tf;
    ExpectRefused(task, {"tf"});
  }
  Task tiny = ValidUr5eTask();
  tiny.tf = 1e-300;  // > 0 and finite: accepted
  EXPECT_TRUE(CheckTask(model(), tiny, nullptr));
}

TEST_F(CheckTaskTest, RefusesConfigurationsOutsideTheJointLimits) {
  ASSERT_NEAR(model().limits[2].upper, M_PI, 1e-15);
  ASSERT_NEAR(model().limits[2].lower, -M_PI, 1e-15);
  Task task = ValidUr5eTask();
  task.qf(2) = 3.5;
  ExpectRefused(task, {"qf[2] = 3.5", "above the upper limit", "3.14159", "elbow_joint"});
  task = ValidUr5eTask();
  task.q0(2) = -3.5;
  ExpectRefused(task, {"q0[2] = -3.5", "below the lower limit", "-3.14159", "elbow_joint"});
  task = ValidUr5eTask();
  task.q0(2) = std::nextafter(M_PI, 4.0);  // just above
  ExpectRefused(task, {"q0[2]", "above the upper limit", "elbow_joint"});
  // The other joints have +-2 pi.
  task = ValidUr5eTask();
  task.qf(0) = 6.3;
  ExpectRefused(task, {"qf[0] = 6.3", "above the upper limit", "shoulder_pan_joint"});
  task = ValidUr5eTask();
  task.q0(4) = -7.0;
  ExpectRefused(task, {"q0[4] = -7", "below the lower limit", "wrist_2_joint"});
  task = ValidUr5eTask();
  task.qf(5) = 4.0;  // within +-2 pi for wrist_3_joint
  EXPECT_TRUE(CheckTask(model(), task, nullptr));

  // The exact message of the header's example.
  task = ValidUr5eTask();
  task.qf(3) = 3.5;
  task.qf(2) = 3.5;
  std::string error;
  EXPECT_FALSE(CheckTask(model(), task, &error));
  EXPECT_EQ(error, "qf[2] = 3.5 is above the upper limit 3.14159 of elbow_joint");

  // SCARA: joint2 is limited to +-3.
  const dynamics::Robot scara = dynamics::LoadRobot("scara");
  Task s;
  s.q0 = Eigen::Vector2d(0.0, 0.0);
  s.qf = Eigen::Vector2d(1.0, -3.2);
  s.tf = 3.0;
  EXPECT_FALSE(CheckTask(scara.model, s, &error));
  EXPECT_NE(error.find("below the lower limit"), std::string::npos) << error;
  EXPECT_NE(error.find("joint2"), std::string::npos) << error;
}

// ---- the long way round --------------------------------------------------------------------

TEST_F(CheckTaskTest, ListsJointsWithAShorterGoalWithinTheirLimits) {
  Task task = ValidUr5eTask();  // every joint moves by 0.5 rad
  EXPECT_TRUE(JointsWithShorterGoal(model(), task).empty());
  EXPECT_EQ(ShorterGoalWarning(model(), task), "");

  // shoulder_pan 3.0 -> -3.0 turns 6 rad; -3.0 + 2 pi = 3.28 is inside +-2 pi and 0.28 away.
  task.q0(0) = 3.0;
  task.qf(0) = -3.0;
  // elbow 3.0 -> -3.0 likewise, but -3.0 + 2 pi is outside its +-pi: the long way is the only one.
  task.q0(2) = 3.0;
  task.qf(2) = -3.0;
  // wrist_3 5.0 -> -4.0 (9 rad): -4.0 + 2 pi = 2.28 is inside, 2.72 away.
  task.q0(5) = 5.0;
  task.qf(5) = -4.0;
  // wrist_1 turning exactly pi: its other way is as long, not shorter.
  task.qf(3) = task.q0(3) + M_PI;
  ASSERT_TRUE(CheckTask(model(), task, nullptr));
  EXPECT_EQ(JointsWithShorterGoal(model(), task), (std::vector<int>{0, 5}));
  const std::string w = ShorterGoalWarning(model(), task);
  for (const char* needle : {"warning: ", "shoulder_pan_joint (qf[0] = -3 -> 3.28319)",
                             "wrist_3_joint (qf[5] = -4 -> 2.28319)", "could reach their goals",
                             "the short way within their limits", "solved as given"}) {
    EXPECT_NE(w.find(needle), std::string::npos) << "'" << w << "' lacks '" << needle << "'";
  }
  EXPECT_EQ(w.find("elbow_joint"), std::string::npos) << w;
  EXPECT_EQ(w.find("wrist_1_joint"), std::string::npos) << w;
  EXPECT_EQ(w.find('\n'), std::string::npos) << "one line";

  // One joint: the singular wording. A turn of 6 rad on shoulder_lift the other way round.
  Task one = ValidUr5eTask();
  one.q0(1) = -3.0;
  one.qf(1) = 3.0;
  EXPECT_EQ(ShorterGoalWarning(model(), one),
            "warning: shoulder_lift_joint (qf[1] = 3 -> -3.28319) could reach its goal the short "
            "way within its limits; the task is solved as given");
}

TEST_F(CheckTaskTest, ShorterGoalOfAContinuousJoint) {
  const dynamics::Robot pendulum = dynamics::LoadRobot("pendulum");
  Task task;
  task.q0 = Eigen::VectorXd::Constant(1, 0.0);
  task.qf = Eigen::VectorXd::Constant(1, 3.0);
  task.tf = 1.0;
  EXPECT_TRUE(JointsWithShorterGoal(pendulum.model, task).empty());
  task.qf(0) = 4.0;  // 4 - 2 pi = -2.28 is nearer
  EXPECT_EQ(JointsWithShorterGoal(pendulum.model, task), (std::vector<int>{0}));
  task.qf(0) = 20.0;  // several turns
  EXPECT_EQ(JointsWithShorterGoal(pendulum.model, task), (std::vector<int>{0}));
  task.qf(0) = kNan;
  EXPECT_TRUE(JointsWithShorterGoal(pendulum.model, task).empty());
}

}  // namespace
}  // namespace ecotraj::ocp
