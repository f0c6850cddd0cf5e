// The planner end to end (learning/planner/planner.h): boundary conditions of every candidate,
// the best candidate and the returned trajectory, the output at any rate, refusal of bad input,
// and one const planner shared by threads.
#include "ecotraj/learning/planner/planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <thread>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/prior.h"
#include "tests/learning/planner/planner_fixture.h"

namespace ecotraj::learning {
namespace {

using testing::TestPlanner;
class PlannerTest : public testing::PlannerFixture {};

// Largest boundary violation of every candidate of the last plan (and of the polished
// combination, whichever coefficients it holds: every combination keeps the conditions).
double WorstCandidateBoundaryError(TestPlanner& p) {
  const ocp::Task& task = p.ws.task;
  double worst = 0.0;
  Eigen::MatrixXd q(2, 2), v(2, 2), a(2, 2);
  const double ends[2] = {0.0, task.tf};
  for (int c = Planner::kPolished; c < p.planner.num_candidates(); ++c) {
    if (c == -1) continue;  // not a candidate index
    p.Evaluate(c, ends, 2, q, v, a);
    worst = std::max({worst, (q.col(0) - task.q0).cwiseAbs().maxCoeff(),
                      (q.col(1) - task.qf).cwiseAbs().maxCoeff(), v.cwiseAbs().maxCoeff()});
  }
  return worst;
}

TEST_F(PlannerTest, BoundaryConditionsHoldForEveryCandidateInsideAndFarOutside) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  PlannerOptions o;
  o.samples = 5;
  TestPlanner gp(Planner(robot_->model, *gp_, o));
  for (double spread : {1.0, 3.0}) {
    for (const ocp::Task& task : Tasks(300, spread, 11)) {
      for (TestPlanner* p : {&nn, &gp}) {
        ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
        EXPECT_LE(p->result().boundary_error, 1e-12);
        EXPECT_LE(WorstCandidateBoundaryError(*p), 1e-12);
      }
    }
  }
}

// Single-precision network layers (PlannerOptions::float32): the boundary conditions hold as
// exactly as in double (the residual is scaled by s(xi) in double), and every candidate's
// energy and the plan's saving are the double path's up to float rounding.
TEST_F(PlannerTest, Float32KeepsTheBoundaryConditionsAndTheEnergies) {
  PlannerOptions o;
  o.float32 = true;
  o.output_rate_hz = 100.0;
  o.max_duration_s = 5.0;
  PlannerOptions d = o;
  d.float32 = false;
  TestPlanner f32(Planner(robot_->model, *ensemble_, o));
  TestPlanner f64(Planner(robot_->model, *ensemble_, d));
  for (const ocp::Task& task : Tasks(100, 1.0, 12)) {
    ASSERT_EQ(f32.Plan(task), PlanStatus::kOk);
    ASSERT_EQ(f64.Plan(task), PlanStatus::kOk);
    EXPECT_LE(f32.result().boundary_error, 1e-12);
    EXPECT_LE(WorstCandidateBoundaryError(f32), 1e-12);
    const double scale = 1.0 + std::abs(f64.result().prior_energy_j);
    EXPECT_LE((f32.result().energies - f64.result().energies).cwiseAbs().maxCoeff(), 1e-5 * scale);
    EXPECT_NEAR(f32.result().energy_j, f64.result().energy_j, 1e-5 * scale);
    EXPECT_NEAR(f32.result().saving, f64.result().saving, 1e-5);
    const int last = f32.result().points - 1;
    EXPECT_LE((f32.result().q.col(last) - task.qf).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LE(f32.result().v.col(last).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST_F(PlannerTest, NaiveModelViolatesTheBoundaryConditions) {
  TestPlanner naive(Planner(robot_->model, *naive_));
  EXPECT_FALSE(naive.planner.residual());
  int violated = 0;
  const std::vector<ocp::Task> tasks = Tasks(50, 1.0, 12);
  for (const ocp::Task& task : tasks) {
    ASSERT_EQ(naive.Plan(task), PlanStatus::kOk);
    if (naive.result().boundary_error > 1e-6) ++violated;
  }
  EXPECT_EQ(violated, static_cast<int>(tasks.size()));
}

TEST_F(PlannerTest, BestIsTheLowestScoreAndNoWorseThanTheMean) {
  PlannerOptions o;
  o.samples = 8;
  TestPlanner gp(Planner(robot_->model, *gp_, o));
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  for (const ocp::Task& task : Tasks(50, 1.0, 13)) {
    for (TestPlanner* p : {&nn, &gp}) {
      ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
      const PlanResult& r = p->result();
      EXPECT_EQ(r.energies.size(), p->planner.num_candidates());
      EXPECT_LE(r.candidate_energy_j, r.mean_energy_j);
      EXPECT_DOUBLE_EQ(r.candidate_energy_j, r.energies.minCoeff());
      EXPECT_DOUBLE_EQ(r.candidate_energy_j, r.energies(r.best));
      // The polish never returns more than the best candidate, on the polish's rule.
      EXPECT_LE(r.energy_j, r.unpolished_energy_j);
      EXPECT_TRUE(r.returned == r.best || r.returned == Planner::kPolished);
      if (r.returned == r.best) {
        EXPECT_EQ(r.energy_j, r.unpolished_energy_j);
      }
      EXPECT_DOUBLE_EQ(r.saving, (r.prior_energy_j - r.energy_j) / std::abs(r.prior_energy_j));
      EXPECT_EQ(p->planner.ReturnedName(r), r.returned == Planner::kPolished
                                                ? "polished " + p->planner.CandidateName(r.best)
                                                : p->planner.CandidateName(r.best));
    }
  }
}

TEST_F(PlannerTest, OutputAtAnyRateEndsExactlyAtTheGoal) {
  for (bool exact : {false, true}) {
    PlannerOptions o;
    o.output_rate_hz = 37.0;
    o.max_duration_s = 5.0;
    o.exact_output = exact;
    TestPlanner nn(Planner(robot_->model, *ensemble_, o));
    for (const ocp::Task& task : Tasks(10, 1.0, 19)) {
      ASSERT_EQ(nn.Plan(task), PlanStatus::kOk);
      const PlanResult& r = nn.result();
      EXPECT_EQ(r.points, static_cast<int>(std::ceil(task.tf * 37.0 - 1e-9)) + 1);
      EXPECT_DOUBLE_EQ(r.t(r.points - 1), task.tf);
      EXPECT_LE((r.q.col(0) - task.q0).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE((r.q.col(r.points - 1) - task.qf).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE(r.v.col(0).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE(r.v.col(r.points - 1).cwiseAbs().maxCoeff(), 1e-12);
      if (exact) {
        Eigen::MatrixXd q(2, 1), v(2, 1), a(2, 1);
        nn.Evaluate(r.returned, &r.t(3), 1, q, v, a);
        EXPECT_LE((q.col(0) - r.q.col(3)).cwiseAbs().maxCoeff(), 1e-12);
      }
    }
    const ocp::Task too_long{Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2), 6.0};
    EXPECT_EQ(nn.Plan(too_long), PlanStatus::kInvalidTask);
    EXPECT_NE(nn.planner.DescribeInvalidTask(too_long).find("capacity"), std::string::npos);
  }
}

// Largest difference of the interpolated output (the default) from the regressor evaluated at
// every output point, relative to the residual's own largest value, velocity and acceleration,
// over seeded tasks inside and far outside the data.
Eigen::Vector3d RelativeOutputError(TestPlanner& p, const std::vector<ocp::Task>& tasks) {
  Eigen::Vector3d worst = Eigen::Vector3d::Zero();
  for (const ocp::Task& task : tasks) {
    EXPECT_EQ(p.Plan(task), PlanStatus::kOk);
    const PlanResult& r = p.result();
    Eigen::MatrixXd q(2, r.points), v(2, r.points), a(2, r.points);
    p.Evaluate(r.returned, r.t.data(), r.points, q, v, a);
    const ocp::CubicPrior prior(task.q0, task.qf, task.tf);
    Eigen::MatrixXd rq(2, r.points), rv(2, r.points), ra(2, r.points);
    for (int k = 0; k < r.points; ++k) {
      Eigen::VectorXd pq(2), pv(2), pa(2);
      prior.Evaluate(r.t(k), pq, pv, pa);
      rq.col(k) = q.col(k) - pq;
      rv.col(k) = v.col(k) - pv;
      ra.col(k) = a.col(k) - pa;
    }
    worst = worst.cwiseMax(Eigen::Vector3d(
        (r.q.leftCols(r.points) - q).cwiseAbs().maxCoeff() / rq.cwiseAbs().maxCoeff(),
        (r.v.leftCols(r.points) - v).cwiseAbs().maxCoeff() / rv.cwiseAbs().maxCoeff(),
        (r.a.leftCols(r.points) - a).cwiseAbs().maxCoeff() / ra.cwiseAbs().maxCoeff()));
  }
  return worst;
}

// For a smooth residual the interpolated output is the regressor's to a small fraction of the
// residual, and the error falls at the Hermite orders as the knots get denser with the score
// intervals (h^6, h^5, h^4 for h / 4: factors of at least 4^5.5, 4^4.5, 4^3.5). Smooth models:
// the GP, and an ensemble of seeded initial networks. (The fixture's ensemble, trained briefly
// on 21 samples per task, wiggles between them faster than any knot spacing here resolves.)
TEST_F(PlannerTest, InterpolatedOutputMatchesTheRegressor) {
  std::vector<ocp::Task> tasks = Tasks(40, 1.0, 23);
  for (const ocp::Task& t : Tasks(40, 3.0, 24)) tasks.push_back(t);
  NnEnsemble smooth;
  smooth.robot = "scara";
  for (int m = 0; m < 3; ++m) {
    ResidualNetwork net(TargetKind::kResidual, 2, {16, 16});
    net.parameters = net.mlp().InitialParameters(m + 1);
    smooth.members.push_back(net);
  }
  PlannerOptions o;
  o.output_rate_hz = 200.0;
  o.max_duration_s = 5.0;
  o.samples = 6;
  o.polish_iterations = 0;  // the regressor's own candidates (the polish changes with the rule)
  o.float32 = false;        // the interpolation's error, not the layers' rounding
  TestPlanner gp(Planner(robot_->model, *gp_, o));
  TestPlanner coarse(Planner(robot_->model, smooth, o));
  o.score_intervals = 16;
  TestPlanner fine(Planner(robot_->model, smooth, o));
  const Eigen::Vector3d gp_error = RelativeOutputError(gp, tasks);
  const Eigen::Vector3d e4 = RelativeOutputError(coarse, tasks);
  const Eigen::Vector3d e16 = RelativeOutputError(fine, tasks);
  std::printf(
      "relative output error: GP %.2e %.2e %.2e, NN 4 intervals %.2e %.2e %.2e, "
      "16 intervals %.2e %.2e %.2e\n",
      gp_error(0), gp_error(1), gp_error(2), e4(0), e4(1), e4(2), e16(0), e16(1), e16(2));
  for (const Eigen::Vector3d& e : {gp_error, e4}) {
    EXPECT_LE(e(0), 1e-6);
    EXPECT_LE(e(1), 1e-5);
    EXPECT_LE(e(2), 1e-4);
  }
  EXPECT_GE(e4(0) / e16(0), std::pow(4.0, 5.5));
  EXPECT_GE(e4(1) / e16(1), std::pow(4.0, 4.5));
  EXPECT_GE(e4(2) / e16(2), std::pow(4.0, 3.5));
}

// Bad tasks get a status from Plan; a model for another robot and invalid options are refused
// when the planner is built (no planner exists that could plan with them).
TEST_F(PlannerTest, BadInputGetsAStatus) {
  TestPlanner nn(Planner(robot_->model, *ensemble_));
  const ocp::Task good{Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2), 1.0};
  ASSERT_EQ(nn.Plan(good), PlanStatus::kOk);
  std::vector<ocp::Task> bad(5, good);
  bad[0].q0(1) = std::nan("");
  bad[1].tf = 0.0;
  bad[2].tf = -1.0;
  bad[3].qf = Eigen::VectorXd::Ones(3);
  bad[4].qf(1) = 3.5;  // above joint2's upper limit 3
  for (const ocp::Task& task : bad) {
    EXPECT_EQ(nn.Plan(task), PlanStatus::kInvalidTask);
    EXPECT_EQ(nn.result().status, PlanStatus::kInvalidTask);
    EXPECT_FALSE(nn.planner.DescribeInvalidTask(task).empty());
  }
  EXPECT_NE(nn.planner.DescribeInvalidTask(bad[4]).find("upper limit"), std::string::npos);
  bad[0].tf = std::nan("");
  bad[0].q0(1) = 0.0;
  EXPECT_EQ(nn.Plan(bad[0]), PlanStatus::kInvalidTask);

  NnEnsemble other = *ensemble_;
  other.robot = "ur5e";
  try {
    const Planner wrong(robot_->model, other);
    ADD_FAILURE() << "a model for the ur5e was accepted for the scara";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("ur5e"), std::string::npos) << e.what();
  }
  const dynamics::Robot pendulum = dynamics::LoadRobot("pendulum");
  EXPECT_THROW(Planner(pendulum.model, *gp_), InvalidArgument);
  PlannerOptions o;
  o.score_intervals = 0;
  EXPECT_THROW(Planner(robot_->model, *ensemble_, o), InvalidArgument);
  EXPECT_THROW(Planner(robot_->model, NnEnsemble{}), InvalidArgument);

  // A workspace of another planner is refused with a status, a copy's is accepted.
  const Planner gp(robot_->model, *gp_);
  EXPECT_EQ(gp.Plan(good, &nn.ws), PlanStatus::kWrongWorkspace);
  EXPECT_EQ(nn.planner.Plan(good, nullptr), PlanStatus::kWrongWorkspace);
  const Planner copy = nn.planner;
  EXPECT_EQ(copy.Plan(good, &nn.ws), PlanStatus::kOk);
}

// One const planner planned from several threads, each with its own workspace, gives exactly
// the results of planning the same tasks one after another.
TEST_F(PlannerTest, OneConstPlannerIsSharedByThreads) {
  PlannerOptions o;
  o.samples = 6;
  o.output_rate_hz = 50.0;
  o.max_duration_s = 3.0;
  for (bool gp : {false, true}) {
    const Planner planner =
        gp ? Planner(robot_->model, *gp_, o) : Planner(robot_->model, *ensemble_, o);
    const std::vector<ocp::Task> tasks = Tasks(40, 2.0, 31);
    std::vector<PlanResult> sequential;
    PlannerWorkspace ws(planner);
    for (const ocp::Task& task : tasks) {
      ASSERT_EQ(planner.Plan(task, &ws), PlanStatus::kOk);
      sequential.push_back(ws.result);
    }
    constexpr int kThreads = 4;
    std::vector<std::vector<PlanResult>> results(kThreads);
    std::vector<std::thread> threads;
    for (int k = 0; k < kThreads; ++k) {
      threads.emplace_back([&, k] {
        PlannerWorkspace own(planner);
        for (size_t j = 0; j < tasks.size(); ++j) {
          // Each thread starts at another task, so the threads plan different tasks at once.
          const size_t i = (j + 10 * k) % tasks.size();
          planner.Plan(tasks[i], &own);
          results[k].push_back(own.result);
        }
      });
    }
    for (std::thread& t : threads) t.join();
    for (int k = 0; k < kThreads; ++k) {
      for (size_t j = 0; j < tasks.size(); ++j) {
        const PlanResult& want = sequential[(j + 10 * k) % tasks.size()];
        const PlanResult& got = results[k][j];
        ASSERT_EQ(got.status, PlanStatus::kOk);
        EXPECT_EQ(got.energies, want.energies) << "thread " << k << " plan " << j;
        EXPECT_EQ(got.energy_j, want.energy_j);
        EXPECT_EQ(got.returned, want.returned);
        EXPECT_EQ(got.node_std, want.node_std);
        ASSERT_EQ(got.points, want.points);
        EXPECT_EQ(got.q.leftCols(got.points), want.q.leftCols(want.points));
      }
    }
  }
}

}  // namespace
}  // namespace ecotraj::learning
