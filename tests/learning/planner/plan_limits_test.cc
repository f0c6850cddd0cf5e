// The plan's limit check (learning/planner/plan_limits.h) and its repair by the constrained
// refine (refine.h): a plan that exceeds a torque limit is kLimitsViolated, still readable, and
// the oracle warm-started from it returns a trajectory that holds the limit.
#include "ecotraj/learning/planner/plan_limits.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "ecotraj/learning/planner/refine.h"
#include "ecotraj/ocp/limits.h"
#include "tests/learning/planner/planner_fixture.h"

namespace ecotraj::learning {
namespace {

using testing::TestPlanner;
class PlanLimitsTest : public testing::PlannerFixture {};

const ocp::Task kTask{(Eigen::VectorXd(2) << -0.5, 0.3).finished(),
                      (Eigen::VectorXd(2) << 0.8, -0.6).finished(), 1.2};

TEST_F(PlanLimitsTest, APlanWithinTheLimitsStaysOk) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  ASSERT_EQ(nn.Plan(kTask), PlanStatus::kOk);
  EXPECT_FALSE(nn.result().limits.checked);
  EXPECT_EQ(CheckPlanLimits(nn.planner, &nn.ws), PlanStatus::kOk);
  EXPECT_TRUE(nn.result().limits.checked);
  EXPECT_TRUE(nn.result().limits.feasible);
  EXPECT_LT(nn.result().limits.max_torque_ratio, 1.0);
  EXPECT_GT(nn.result().limits.max_torque_ratio, 0.0);
  // The same check as the oracle's, on the returned trajectory.
  const ocp::LimitsReport direct =
      ocp::CheckLimits(robot_->model, *nn.Candidate(nn.result().returned));
  EXPECT_EQ(direct.max_torque_ratio, nn.result().limits.max_torque_ratio);
  // A new plan clears the report.
  ASSERT_EQ(nn.Plan(kTask), PlanStatus::kOk);
  EXPECT_FALSE(nn.result().limits.checked);
}

// A very short tf: the learned trajectory, like the cubic, needs more torque than the SCARA
// has (50 N m per joint).
TEST_F(PlanLimitsTest, AVeryShortMotionViolatesTheTorqueLimit) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  ocp::Task fast = kTask;
  fast.tf = 0.3;
  ASSERT_EQ(nn.Plan(fast), PlanStatus::kOk);
  EXPECT_EQ(CheckPlanLimits(nn.planner, &nn.ws), PlanStatus::kLimitsViolated);
  EXPECT_STREQ(ToString(PlanStatus::kLimitsViolated), "limits violated");
  EXPECT_GT(nn.result().limits.max_torque_ratio, 1.001);
  EXPECT_FALSE(nn.result().limits.feasible);
  ASSERT_FALSE(nn.result().limits.active.empty());
  EXPECT_TRUE(nn.result().limits.active[0].violated);
  EXPECT_TRUE(HoldsPlan(nn.result().status));
  EXPECT_NO_THROW(nn.Candidate(nn.result().returned));  // still readable
}

// The planner on a SCARA whose torque limits are 80 % of what the plan needs: violated, and
// the refine (oracle with limits, warm-started from the plan) repairs it.
TEST_F(PlanLimitsTest, RefineRepairsAViolatingPlan) {
  dynamics::Model model = robot_->model;
  {
    TestPlanner probe(Planner(robot_->model, *ensemble_));
    ASSERT_EQ(probe.Plan(kTask), PlanStatus::kOk);
    ASSERT_EQ(CheckPlanLimits(probe.planner, &probe.ws), PlanStatus::kOk);
    const double peak = probe.result().limits.max_torque_ratio;
    for (auto& l : model.limits) l.effort *= 0.8 * peak;
  }
  dynamics::Robot robot = *robot_;
  robot.model = model;
  TestPlanner nn(Planner(robot.model, *ensemble_));
  ASSERT_EQ(nn.Plan(kTask), PlanStatus::kOk);
  ASSERT_EQ(CheckPlanLimits(nn.planner, &nn.ws), PlanStatus::kLimitsViolated);
  EXPECT_NEAR(nn.result().limits.max_torque_ratio, 1.0 / 0.8, 1e-9);
  RefineOptions ro;
  ro.oracle.max_iterations = 50;
  ro.oracle.verify = false;
  const ocp::OracleSolution s = Refine(robot, nn.planner, &nn.ws, ro);
  EXPECT_TRUE(s.converged()) << ocp::ToString(s.status) << ": " << s.message;
  EXPECT_TRUE(s.limits.checked);
  EXPECT_TRUE(s.limits.feasible);
  EXPECT_LE(s.limits.max_torque_ratio, 1.001);
  EXPECT_GT(s.outer_iterations, 0);
  // With the limits off the refine goes to the unconstrained optimum, which exceeds them.
  ro.oracle.limits = false;
  const ocp::OracleSolution free = Refine(robot, nn.planner, &nn.ws, ro);
  EXPECT_FALSE(free.limits.checked);
  EXPECT_FALSE(ocp::CheckLimits(robot.model, *free.trajectory).feasible);
  EXPECT_LE(free.energy.energy_j, s.energy.energy_j);
}

// CheckPlanLimits evaluates the regressor once per batch of check times (the check's
// Trajectory::EvaluateMany); the report must be that of the check on the trajectory evaluated one
// time at a time, field by field, for every kind of returned trajectory (polished, a candidate,
// the GP's), for check options whose times are not a multiple of the planner's batch, and with
// and without the screen.
class OneTimeAtATime final : public ocp::Trajectory {
 public:
  explicit OneTimeAtATime(const ocp::Trajectory& inner) : inner_(inner) {}
  int nv() const override { return inner_.nv(); }
  double tf() const override { return inner_.tf(); }
  std::vector<double> Breakpoints() const override { return inner_.Breakpoints(); }
  void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                Eigen::Ref<Eigen::VectorXd> a) const override {
    inner_.Evaluate(t, q, v, a);
  }  // EvaluateMany: the default, Evaluate at each time

 private:
  const ocp::Trajectory& inner_;
};

void ExpectSameReport(const ocp::LimitsReport& a, const ocp::LimitsReport& b) {
  EXPECT_EQ(a.feasible, b.feasible);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.max_torque_ratio, b.max_torque_ratio);
  EXPECT_EQ(a.max_velocity_ratio, b.max_velocity_ratio);
  EXPECT_EQ(a.max_position_violation_rad, b.max_position_violation_rad);
  ASSERT_EQ(a.active.size(), b.active.size());
  for (size_t k = 0; k < a.active.size(); ++k) {
    EXPECT_EQ(a.active[k].joint, b.active[k].joint);
    EXPECT_EQ(a.active[k].kind, b.active[k].kind);
    EXPECT_EQ(a.active[k].peak, b.active[k].peak);
    EXPECT_EQ(a.active[k].violated, b.active[k].violated);
  }
}

TEST_F(PlanLimitsTest, TheBatchedCheckIsTheOneTimeAtATimeCheck) {
  ocp::LimitCheckOptions odd;
  odd.min_samples = 1237;
  ocp::LimitCheckOptions coarse;
  coarse.min_samples = 2;  // 64 samples: the per-piece count
  ocp::LimitCheckOptions dense;
  dense.screen_stride = 1;
  int screened = 0, dense_decided = 0;  // with the screen on
  for (const bool gp : {false, true}) {
    for (const int polish : {1, 0}) {
      PlannerOptions o;
      o.polish_iterations = polish;
      o.samples = 4;
      TestPlanner p(gp ? Planner(robot_->model, *gp_, o) : Planner(robot_->model, *ensemble_, o));
      for (const double tf : {1.2, 0.3}) {
        ocp::Task task = kTask;
        task.tf = tf;
        for (const ocp::LimitCheckOptions& options :
             {ocp::LimitCheckOptions{}, odd, coarse, dense}) {
          ASSERT_EQ(p.Plan(task), PlanStatus::kOk);
          const std::unique_ptr<ocp::Trajectory> returned = p.Candidate(p.result().returned);
          const ocp::LimitsReport direct =
              ocp::CheckLimits(robot_->model, OneTimeAtATime(*returned), options);
          const PlanStatus status = CheckPlanLimits(p.planner, &p.ws, options);
          EXPECT_EQ(status, direct.feasible ? PlanStatus::kOk : PlanStatus::kLimitsViolated);
          const int all = std::max(options.min_samples, 64);  // one piece
          EXPECT_EQ(p.result().limits.samples,
                    p.result().limits.screened ? (all - 2) / options.screen_stride + 2 : all);
          EXPECT_EQ(p.result().limits.screened, direct.screened);
          if (options.screen_stride > 1) (direct.screened ? screened : dense_decided) += 1;
          ExpectSameReport(p.result().limits, direct);
        }
      }
    }
  }
  EXPECT_GT(screened, 0);  // both ways of deciding were compared
  EXPECT_GT(dense_decided, 0);
}

// Each kind of limit is caught by the batched check: a velocity limit and a position bound
// just inside the plan's peak (beyond the 0.1 % tolerance) make it kLimitsViolated and name
// the joint; at the peak plus the tolerance it passes.
TEST_F(PlanLimitsTest, AVelocityOrPositionExcessIsCaught) {
  TestPlanner probe(Planner(robot_->model, *ensemble_));
  ASSERT_EQ(probe.Plan(kTask), PlanStatus::kOk);
  ocp::LimitCheckOptions dense;  // the peak itself, not the screen's (limits.h)
  dense.screen_stride = 1;
  ASSERT_EQ(CheckPlanLimits(probe.planner, &probe.ws, dense), PlanStatus::kOk);
  const ocp::LimitsReport base = probe.result().limits;
  ASSERT_GT(base.max_velocity_ratio, 0.0);
  for (const double factor : {0.99, 1.0}) {
    dynamics::Model model = robot_->model;
    for (auto& l : model.limits) l.velocity *= factor * base.max_velocity_ratio;
    TestPlanner nn(Planner(model, *ensemble_));
    ASSERT_EQ(nn.Plan(kTask), PlanStatus::kOk);
    const PlanStatus status = CheckPlanLimits(nn.planner, &nn.ws);
    EXPECT_EQ(status, factor < 1.0 ? PlanStatus::kLimitsViolated : PlanStatus::kOk) << factor;
    EXPECT_NEAR(nn.result().limits.max_velocity_ratio, 1.0 / factor, 1e-9);
    if (factor < 1.0) {
      bool named = false;
      for (const ocp::ActiveLimit& l : nn.result().limits.active) {
        named = named || (l.kind == ocp::LimitKind::kVelocity && l.violated);
      }
      EXPECT_TRUE(named);
    }
  }
  // A position bound halfway into the largest overshoot of the returned trajectory past its
  // ends (the task itself stays inside the bounds): joint 1 starts and ends at 0.2, so the
  // learned residual moves it away and back.
  const ocp::Task still{(Eigen::VectorXd(2) << -0.5, 0.2).finished(),
                        (Eigen::VectorXd(2) << 0.8, 0.2).finished(), 1.2};
  ASSERT_EQ(probe.Plan(still), PlanStatus::kOk);
  const std::unique_ptr<ocp::Trajectory> returned = probe.Candidate(probe.result().returned);
  Eigen::VectorXd q(2), v(2), a(2), hi = Eigen::VectorXd::Constant(2, -1e300),
                                    lo = Eigen::VectorXd::Constant(2, 1e300);
  for (int k = 0; k <= 2000; ++k) {
    returned->Evaluate(still.tf * k / 2000.0, q, v, a);
    hi = hi.cwiseMax(q);
    lo = lo.cwiseMin(q);
  }
  int joint = 0;
  bool upper = true;
  double overshoot = 0.0;
  for (int i = 0; i < 2; ++i) {
    const double up = hi(i) - std::max(still.q0(i), still.qf(i));
    const double down = std::min(still.q0(i), still.qf(i)) - lo(i);
    if (up > overshoot) joint = i, upper = true, overshoot = up;
    if (down > overshoot) joint = i, upper = false, overshoot = down;
  }
  ASSERT_GT(overshoot, 0.004) << "the plan does not overshoot its ends";
  dynamics::Model model = robot_->model;
  if (upper) {
    model.limits[joint].upper = hi(joint) - 0.5 * overshoot;
  } else {
    model.limits[joint].lower = lo(joint) + 0.5 * overshoot;
  }
  TestPlanner nn(Planner(model, *ensemble_));
  ASSERT_EQ(nn.Plan(still), PlanStatus::kOk);
  EXPECT_EQ(CheckPlanLimits(nn.planner, &nn.ws), PlanStatus::kLimitsViolated);
  EXPECT_NEAR(nn.result().limits.max_position_violation_rad, 0.5 * overshoot, 1e-4);
}

TEST_F(PlanLimitsTest, LeavesAFailedPlanAlone) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  ocp::Task bad = kTask;
  bad.tf = -1.0;
  ASSERT_EQ(nn.Plan(bad), PlanStatus::kInvalidTask);
  EXPECT_EQ(CheckPlanLimits(nn.planner, &nn.ws), PlanStatus::kInvalidTask);
  EXPECT_FALSE(nn.result().limits.checked);
  EXPECT_EQ(CheckPlanLimits(nn.planner, nullptr), PlanStatus::kWrongWorkspace);
}

}  // namespace
}  // namespace ecotraj::learning
