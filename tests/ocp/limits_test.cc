// Joint limits in the oracle: the dense check, the hinge residuals' analytic Jacobians against
// central differences, closed-form constrained optima of the one-joint free inertia (torque and
// velocity limits), the unconstrained optimum returned untouched when no limit is active, and
// infeasible tasks reported as such.
#include "ecotraj/ocp/limits.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/ocp/collocation_cost.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "tests/common/robots.h"

namespace ecotraj::ocp {
namespace {

Task OneJointTask(double dq, double tf) {
  return Task{Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, dq), tf};
}

// The free inertia I = 1 with r = 1 and no friction: u = a, E = int u^2 (rest to rest, the
// mechanical part integrates to 0). `limits` adds keys to the joint's actuator entry.
dynamics::Robot UnitInertia(const std::string& limits) {
  return test::FreeInertiaRobot(1.0, R"({"r": 1)" + limits + "}");
}

// Degree 3 on uniform knots: u = q'' is continuous piecewise linear with kinks on the
// breakpoints, so with 12 segments the clipped optima below (kinks at t = 1/4, 3/4) are in the
// trial space exactly.
OracleOptions CubicSplineOptions() {
  OracleOptions o;
  o.degree = 3;
  o.segments = 12;
  o.knot_grading = 0.0;
  o.verify = false;
  return o;
}

// A seeded random spline of `model`'s robot: each joint's ends within 30 % of its range around
// the middle (+-3 rad without limits), tf in [1, 5] s, a random residual of 0.05 rad.
ResidualSplineTrajectory RandomSpline(const dynamics::Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const int n = model.nv();
  Task task;
  task.q0 = Eigen::VectorXd::Zero(n);
  task.qf = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    const dynamics::JointLimits& l = model.limits[i];
    const double lo = l.has_lower() ? l.lower : -3.0, hi = l.has_upper() ? l.upper : 3.0;
    task.q0(i) = 0.5 * (lo + hi) + 0.3 * (hi - lo) * uni(rng);
    task.qf(i) = 0.5 * (lo + hi) + 0.3 * (hi - lo) * uni(rng);
  }
  task.tf = 1.0 + 2.0 * (uni(rng) + 1.0);
  ResidualSplineTrajectory spline(task, 5, 12, 0.9);
  Eigen::MatrixXd free(n, spline.num_free());
  for (int k = 0; k < free.size(); ++k) free(k) = 0.05 * uni(rng);
  spline.SetFreeCoefficients(free);
  return spline;
}

// The check of joint i's limits alone (its own peaks).
LimitsReport CheckJointAlone(const dynamics::Model& model, const Trajectory& trajectory, int i,
                             const LimitCheckOptions& options) {
  dynamics::Model alone = model;
  for (int j = 0; j < model.nv(); ++j) {
    if (j != i) alone.limits[j] = dynamics::JointLimits{};
  }
  return CheckLimits(alone, trajectory, options);
}

TEST(CheckLimits, MeasuresPeaksAndFlagsViolations) {
  // The cubic of a 1 rad move in 1 s: peak |u| = 6 N m at the ends, peak |v| = 1.5 rad/s.
  const dynamics::Robot robot = UnitInertia(
      R"(, "effort_limit_nm": 6.003, "velocity_limit_rad_s": 1.4, "position_upper_rad": 0.9995)");
  const ResidualSplineTrajectory cubic(OneJointTask(1.0, 1.0), 5, 12, 0.9);
  const LimitsReport r = CheckLimits(robot.model, cubic);
  EXPECT_TRUE(r.checked);
  EXPECT_NEAR(r.max_torque_ratio, 6.0 / 6.003, 1e-12);
  EXPECT_NEAR(r.max_velocity_ratio, 1.5 / 1.4, 1e-9);
  EXPECT_NEAR(r.max_position_violation_rad, 5e-4, 1e-12);
  EXPECT_NEAR(r.max_violation(), 1.5 / 1.4 - 1.0, 1e-9);
  EXPECT_FALSE(r.feasible);  // the velocity; torque is active, position within 1e-3 rad
  ASSERT_EQ(r.active.size(), 3u);
  EXPECT_EQ(r.active[0].kind, LimitKind::kTorque);
  EXPECT_FALSE(r.active[0].violated);
  EXPECT_EQ(r.active[1].kind, LimitKind::kVelocity);
  EXPECT_TRUE(r.active[1].violated);
  EXPECT_EQ(r.active[2].kind, LimitKind::kPosition);
  EXPECT_FALSE(r.active[2].violated);
  EXPECT_GE(r.samples, 1000);
  EXPECT_STREQ(ToString(LimitKind::kVelocity), "velocity");
}

// The screen (limits.h) decides alone only when the dense pass would find no limit active: on
// seeded random SCARA and UR5e splines with every limit set at a random factor in [0.99, 1.4]
// of its dense peak (and a random residual), a screened report has no active limit, the dense pass
// on the same trajectory none either, and the screen's peaks are below the dense ones by at most an
// eighth of the margin it reports (above them by no more than the dense pass's own sampling error);
// limits within the active band are always left to the dense pass.
TEST(CheckLimits, TheScreenDecidesOnlyWhatTheDensePassWould) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> factor(0.99, 1.4);
  LimitCheckOptions dense;
  dense.screen_stride = 1;
  int screened = 0, left_to_dense = 0;
  for (const char* name : {"scara", "ur5e"}) {
    const dynamics::Robot robot = dynamics::LoadRobot(name);
    const int n = robot.model.nv();
    for (int trial = 0; trial < 40; ++trial) {
      const ResidualSplineTrajectory spline = RandomSpline(robot.model, rng);
      ASSERT_TRUE(std::isfinite(CheckLimits(robot.model, spline, dense).max_torque_ratio));
      // Every limit at its own factor of this trajectory's dense peak.
      dynamics::Model model = robot.model;
      for (int i = 0; i < n; ++i) {
        dynamics::JointLimits& l = model.limits[i];
        const LimitsReport own = CheckJointAlone(robot.model, spline, i, dense);
        if (l.has_effort()) l.effort *= own.max_torque_ratio * factor(rng);
        if (l.has_velocity()) l.velocity *= own.max_velocity_ratio * factor(rng);
      }
      const LimitsReport full = CheckLimits(model, spline, dense);
      const LimitsReport fast = CheckLimits(model, spline);
      EXPECT_FALSE(full.screened);
      if (!fast.screened) {
        ++left_to_dense;
        EXPECT_EQ(fast.samples, full.samples);
        EXPECT_EQ(fast.max_torque_ratio, full.max_torque_ratio);
        EXPECT_EQ(fast.active.size(), full.active.size());
        continue;
      }
      ++screened;
      EXPECT_TRUE(fast.feasible);
      EXPECT_TRUE(fast.active.empty());
      EXPECT_TRUE(full.feasible) << name << " trial " << trial;
      EXPECT_TRUE(full.active.empty()) << name << " trial " << trial;
      EXPECT_LT(fast.samples, full.samples / 5);
      EXPECT_GT(fast.screen_margin, 0.0);
      EXPECT_LE(full.max_torque_ratio - fast.max_torque_ratio, fast.screen_margin / 8);
      EXPECT_LE(fast.max_torque_ratio, full.max_torque_ratio + 1e-6);
      EXPECT_LE(full.max_velocity_ratio - fast.max_velocity_ratio, fast.screen_margin / 8);
      EXPECT_LE(fast.max_velocity_ratio, full.max_velocity_ratio + 1e-6);
    }
  }
  EXPECT_GT(screened, 10);
  EXPECT_GT(left_to_dense, 10);
}

// ScreenShowsViolation proves a violation or says nothing: on the cubic above it finds the
// velocity excess and passes the held limits; on seeded random SCARA and UR5e splines with one
// torque or velocity limit at a random factor in [0.9, 1.1] of its dense peak (the others in
// [1.05, 1.3]), every trajectory it flags fails the
// dense check, and it flags every one whose excess over the tolerance is several times the
// screen's sampling error (a 2 % excess; smaller ones may fall between its samples).
TEST(CheckLimits, TheScreenShowsOnlyViolationsTheCheckFinds) {
  const ResidualSplineTrajectory cubic(OneJointTask(1.0, 1.0), 5, 12, 0.9);
  EXPECT_TRUE(ScreenShowsViolation(
      UnitInertia(R"(, "effort_limit_nm": 6.003, "velocity_limit_rad_s": 1.4)").model, cubic));
  EXPECT_FALSE(ScreenShowsViolation(
      UnitInertia(R"(, "effort_limit_nm": 6.003, "velocity_limit_rad_s": 1.6)").model, cubic));
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> factor(0.9, 1.1), loose(1.05, 1.3);
  int flagged = 0, clear_excess = 0, held = 0;
  for (const char* name : {"scara", "ur5e"}) {
    const dynamics::Robot robot = dynamics::LoadRobot(name);
    const int n = robot.model.nv();
    for (int trial = 0; trial < 40; ++trial) {
      const ResidualSplineTrajectory spline = RandomSpline(robot.model, rng);
      const LimitsReport peaks = CheckLimits(robot.model, spline);
      ASSERT_TRUE(std::isfinite(peaks.max_torque_ratio));
      dynamics::Model model = robot.model;
      double worst_ratio = 0.0;  // the largest dense peak over its new limit
      const int tight = std::uniform_int_distribution<int>(0, 2 * n - 1)(rng);
      for (int i = 0; i < n; ++i) {
        const LimitsReport own = CheckJointAlone(robot.model, spline, i, {});
        dynamics::JointLimits& l = model.limits[i];
        if (l.has_effort()) {
          const double f = tight == 2 * i ? factor(rng) : loose(rng);
          l.effort *= own.max_torque_ratio * f;
          worst_ratio = std::max(worst_ratio, 1.0 / f);
        }
        if (l.has_velocity()) {
          const double f = tight == 2 * i + 1 ? factor(rng) : loose(rng);
          l.velocity *= own.max_velocity_ratio * f;
          worst_ratio = std::max(worst_ratio, 1.0 / f);
        }
      }
      const bool shown = ScreenShowsViolation(model, spline);
      const LimitsReport check = CheckLimits(model, spline);
      if (shown) {
        ++flagged;
        EXPECT_FALSE(check.feasible) << name << " trial " << trial;
      }
      if (check.max_violation() > 0.02) {
        ++clear_excess;
        EXPECT_TRUE(shown) << name << " trial " << trial << ": excess " << check.max_violation();
      }
      if (check.feasible) ++held;
      EXPECT_NEAR(check.max_violation(), std::max(0.0, worst_ratio - 1.0), 1e-9);
    }
  }
  EXPECT_GT(flagged, 20);
  EXPECT_GT(clear_excess, 10);
  EXPECT_GT(held, 5);
}

// Central differences of a CollocationCost with hinge rows, against its analytic Jacobian; rows
// within 1e-5 of their kink (g + lambda / mu = 0) are skipped.
void ExpectHingeJacobiansMatch(const dynamics::Model& model, const Task& task, bool energy,
                               uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const int n = model.nv();
  const int degree = 5, segments = 6;
  ResidualSplineTrajectory trajectory(task, degree, segments, 0.9);
  const int num_free = trajectory.num_free();
  Eigen::MatrixXd free(n, num_free);
  for (int i = 0; i < free.size(); ++i) free(i) = 0.05 * uni(rng);
  trajectory.SetFreeCoefficients(free);
  const CollocationGrid grid(trajectory.basis(), 4);
  dynamics::Data data(model);
  Eigen::VectorXd q(n), v(n), a(n);
  const double mu = 3.0;
  int checked_rows = 0;
  for (const CollocationNode& node : grid.nodes()) {
    std::vector<int> slots, columns;
    for (int k = 0; k <= degree; ++k) {
      const int j = node.first + k - 2;
      if (j >= 0 && j < num_free) {
        slots.push_back(k);
        columns.push_back(j);
      }
    }
    trajectory.Evaluate(node.xi * task.tf, q, v, a);
    const Eigen::VectorXd u = dynamics::Rnea(model, data, q, v, a);
    // Bounds around the current values so that about half the hinges are on.
    std::vector<double> lambdas;
    std::vector<LimitHinge> hinges;
    lambdas.reserve(6 * n);
    for (int i = 0; i < n; ++i) {
      for (LimitKind kind : {LimitKind::kTorque, LimitKind::kVelocity, LimitKind::kPosition}) {
        for (double sign : {1.0, -1.0}) {
          const double x = kind == LimitKind::kTorque     ? u(i)
                           : kind == LimitKind::kVelocity ? v(i)
                                                          : q(i);
          LimitHinge h;
          h.joint = i;
          h.kind = kind;
          h.sign = sign;
          h.scale = kind == LimitKind::kTorque ? 1.0 + std::abs(u(i)) : 0.5;
          h.bound = sign * x + 0.3 * uni(rng) * h.scale;
          lambdas.push_back(0.5 * std::max(0.0, uni(rng)));
          hinges.push_back(h);
        }
      }
    }
    for (size_t h = 0; h < hinges.size(); ++h) hinges[h].lambda = &lambdas[h];
    const std::vector<LimitHinge> copy = hinges;
    const CollocationCost cost(model, task, node, slots, hinges, &mu, energy);
    const int rows = cost.num_residuals();
    const int first_hinge = rows - static_cast<int>(copy.size());
    ASSERT_EQ(first_hinge, energy ? cost.num_residuals() - 6 * n : 0);
    std::vector<Eigen::VectorXd> cols;
    for (int j : columns) cols.push_back(free.col(j));
    std::vector<double*> blocks;
    for (auto& c : cols) blocks.push_back(c.data());
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    std::vector<RowMajor> jac(cols.size(), RowMajor(rows, n));
    std::vector<double*> jac_ptrs;
    for (auto& j : jac) jac_ptrs.push_back(j.data());
    Eigen::VectorXd r0(rows), rp(rows), rm(rows);
    ASSERT_TRUE(cost.Evaluate(blocks.data(), r0.data(), jac_ptrs.data()));
    // The hinge residuals from the header's formula.
    for (size_t h = 0; h < copy.size(); ++h) {
      const LimitHinge& hh = copy[h];
      const double x = hh.kind == LimitKind::kTorque     ? u(hh.joint)
                       : hh.kind == LimitKind::kVelocity ? v(hh.joint)
                                                         : q(hh.joint);
      const double s = (hh.sign * x - hh.bound) / hh.scale + lambdas[h] / mu;
      EXPECT_NEAR(r0(first_hinge + h), std::sqrt(mu) * std::max(0.0, s), 1e-9);
    }
    const double step = 1e-6;
    for (size_t b = 0; b < cols.size(); ++b) {
      for (int c = 0; c < n; ++c) {
        const double keep = cols[b](c);
        cols[b](c) = keep + step;
        ASSERT_TRUE(cost.Evaluate(blocks.data(), rp.data(), nullptr));
        cols[b](c) = keep - step;
        ASSERT_TRUE(cost.Evaluate(blocks.data(), rm.data(), nullptr));
        cols[b](c) = keep;
        for (int r = first_hinge; r < rows; ++r) {
          // Away from the kink: both sides on or both off, and the centre not at it.
          if ((rp(r) > 0.0) != (rm(r) > 0.0) || (r0(r) > 0 && r0(r) < 1e-5)) continue;
          const double fd = (rp(r) - rm(r)) / (2 * step);
          const double scale = std::max(1.0, jac[b].row(r).cwiseAbs().maxCoeff());
          EXPECT_NEAR(jac[b](r, c), fd, 1e-5 * scale)
              << "xi " << node.xi << " block " << b << " col " << c << " hinge row "
              << r - first_hinge;
          ++checked_rows;
        }
      }
    }
  }
  EXPECT_GT(checked_rows, 100);
}

TEST(LimitHinge, AnalyticJacobiansMatchCentralDifferences) {
  const dynamics::Robot ur5e = dynamics::LoadRobot("ur5e");
  Eigen::VectorXd q0(6), qf(6);
  q0 << 0.3, -1.2, 1.0, -0.5, 0.8, 0.1;
  qf << -0.9, -0.4, 2.0, 0.4, -0.6, 1.3;
  for (bool energy : {true, false}) {
    SCOPED_TRACE(energy ? "Gauss node" : "breakpoint (limits only)");
    ExpectHingeJacobiansMatch(ur5e.model, Task{q0, qf, 1.1}, energy, 7);
  }
}

// Torque limit |u| <= U, rest to rest over D in T (u = a): the optimum is u = sat(b (T/2 - t)),
// saturated for |t - T/2| >= T/2 - tau with tau^2 = 3 (T^2/4 - D/U) (from q(T) = D), and
// E = U^2 (T - 4 tau / 3); the limit is active when U < 6 D / T^2 and feasible while
// D <= U T^2 / 4. D = 11/48, U = T = 1: tau = 1/4, E = 2/3 (unconstrained: 12 D^2 = 0.6302).
TEST(OracleLimits, TorqueLimitKnownAnswer) {
  const dynamics::Robot robot = UnitInertia(R"(, "effort_limit_nm": 1.0)");
  const Task task = OneJointTask(11.0 / 48.0, 1.0);
  OracleOptions options = CubicSplineOptions();
  const OracleSolution s = MinEnergyOracle(robot, options).Solve(task);
  ASSERT_TRUE(s.converged()) << ToString(s.status) << ": " << s.message;
  EXPECT_NEAR(s.energy.energy_j, 2.0 / 3.0, 1e-6 * 2.0 / 3.0);
  EXPECT_TRUE(s.limits.feasible);
  EXPECT_LE(s.limits.max_torque_ratio, 1.0 + 1e-6);
  EXPECT_GE(s.limits.max_torque_ratio, 1.0 - 1e-6);
  ASSERT_FALSE(s.limits.active.empty());
  EXPECT_EQ(s.limits.active[0].kind, LimitKind::kTorque);
  EXPECT_GT(s.outer_iterations, 0);
  options.limits = false;
  const OracleSolution free = MinEnergyOracle(robot, options).Solve(task);
  ASSERT_TRUE(free.converged());
  EXPECT_NEAR(free.energy.energy_j, 12.0 * std::pow(11.0 / 48.0, 2), 1e-9);
  EXPECT_FALSE(free.limits.checked);
  EXPECT_GT(s.energy.energy_j, free.energy.energy_j);
}

// Velocity limit |v| <= V: v rises as V - k (t - t1)^2 to V at t1 (u = 0 there), cruises, and
// falls symmetrically; q(T) = D gives t1 = 3 (T - D / V) / 2 and E = int u^2 = 8 V^2 / (3 t1).
// D = 5/6, V = T = 1: t1 = 1/4, E = 32/3 (unconstrained 12 D^2 = 8.333, peak v = 1.25).
TEST(OracleLimits, VelocityLimitKnownAnswer) {
  const dynamics::Robot robot = UnitInertia(R"(, "velocity_limit_rad_s": 1.0)");
  const Task task = OneJointTask(5.0 / 6.0, 1.0);
  const OracleSolution s = MinEnergyOracle(robot, CubicSplineOptions()).Solve(task);
  ASSERT_TRUE(s.converged()) << ToString(s.status) << ": " << s.message;
  EXPECT_NEAR(s.energy.energy_j, 32.0 / 3.0, 1e-6 * 32.0 / 3.0);
  EXPECT_TRUE(s.limits.feasible);
  EXPECT_LE(s.limits.max_velocity_ratio, 1.0 + 1e-3);
}

// Beyond bang-bang (D > U T^2 / 4) no trajectory holds the limit.
TEST(OracleLimits, InfeasibleTaskIsReportedWithItsSmallestViolation) {
  const dynamics::Robot robot = UnitInertia(R"(, "effort_limit_nm": 1.0)");
  const OracleSolution s =
      MinEnergyOracle(robot, CubicSplineOptions()).Solve(OneJointTask(0.3, 1.0));
  EXPECT_EQ(s.status, SolveStatus::kInfeasible) << s.message;
  EXPECT_STREQ(ToString(s.status), "infeasible");
  EXPECT_FALSE(s.limits.feasible);
  // Bang-bang reaches 0.25 of the 0.3 needed: some excess must remain, far below the prior's.
  EXPECT_GT(s.limits.max_torque_ratio, 1.0 + 1e-3);
  EXPECT_LT(s.limits.max_torque_ratio, 6 * 0.3);
  EXPECT_NE(s.message.find("smallest violation"), std::string::npos) << s.message;
}

// No active limit: the unconstrained optimum itself, with no outer iteration.
TEST(OracleLimits, InactiveLimitsReturnTheUnconstrainedOptimum) {
  const dynamics::Robot ur5e = dynamics::LoadRobot("ur5e");
  Eigen::VectorXd q0(6), qf(6);
  q0 << 0.3, -1.2, 1.0, -0.5, 0.8, 0.1;
  qf << -0.9, -0.4, 2.0, 0.4, -0.6, 1.3;
  const Task task{q0, qf, 2.5};
  OracleOptions options;
  options.verify = false;
  const OracleSolution on = MinEnergyOracle(ur5e, options).Solve(task);
  options.limits = false;
  const OracleSolution off = MinEnergyOracle(ur5e, options).Solve(task);
  ASSERT_TRUE(on.converged() && off.converged());
  EXPECT_EQ(on.energy.energy_j, off.energy.energy_j);
  EXPECT_EQ(on.iterations, off.iterations);
  EXPECT_EQ(on.outer_iterations, 0);
  EXPECT_TRUE(on.limits.checked && on.limits.feasible);
  EXPECT_LT(on.limits.max_torque_ratio, 1.0);
}

// Seeded property: random UR5e tasks at short tf. A converged constrained solution holds every
// limit on the dense check and needs at least the unconstrained energy.
TEST(OracleLimits, ConstrainedSolutionsHoldTheLimitsAndCostAtLeastTheOptimum) {
  const dynamics::Robot ur5e = dynamics::LoadRobot("ur5e");
  const uint32_t seed = 20261215;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-1.0, 1.0), tf(0.3, 0.6);
  OracleOptions options;
  options.verify = false;
  OracleOptions off = options;
  off.limits = false;
  int active = 0;
  for (int trial = 0; trial < 8; ++trial) {
    Eigen::VectorXd q0(6), qf(6);
    for (int i = 0; i < 6; ++i) {
      q0(i) = angle(rng);
      qf(i) = angle(rng);
    }
    const Task task{q0, qf, tf(rng)};
    const OracleSolution free = MinEnergyOracle(ur5e, off).Solve(task);
    const OracleSolution s = MinEnergyOracle(ur5e, options).Solve(task);
    SCOPED_TRACE("seed " + std::to_string(seed) + " trial " + std::to_string(trial) + ": " +
                 ToString(s.status) + ": " + s.message);
    ASSERT_TRUE(free.converged());
    if (s.outer_iterations > 0 && s.converged()) ++active;
    if (s.converged()) {
      EXPECT_TRUE(s.limits.feasible);
      EXPECT_LE(s.limits.max_violation(), 1e-3);
      EXPECT_GE(s.energy.energy_j, free.energy.energy_j - 1e-9 * std::abs(free.energy.energy_j));
    } else {
      EXPECT_NE(s.status, SolveStatus::kConverged);
      EXPECT_FALSE(s.limits.feasible && s.status == SolveStatus::kInfeasible);
    }
  }
  EXPECT_GE(active, 2);  // the sample must exercise the constrained path
}

TEST(OracleLimits, OptionsAreValidated) {
  OracleOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.limits_tolerance = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("limits_tolerance"), std::string::npos);
  o = OracleOptions();
  o.limit_check.samples_per_piece = 1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("samples_per_piece"), std::string::npos);
}

}  // namespace
}  // namespace ecotraj::ocp
