// Verification by simulation (CVODES + KDL): consistent plans pass with tiny errors and the energy
// of an independent quadrature, a closed-form energy is reproduced, an inconsistent plan fails,
// and bad input is refused.
#include "ecotraj/ocp/verifier.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/prior.h"
#include "tests/common/options.h"
#include "tests/common/robots.h"

namespace ecotraj::ocp {
namespace {

/// The cubic prior as a Trajectory.
class CubicTrajectory : public Trajectory {
 public:
  CubicTrajectory(const Eigen::VectorXd& q0, const Eigen::VectorXd& qf, double tf)
      : prior_(q0, qf, tf) {}
  int nv() const override { return prior_.nv(); }
  double tf() const override { return prior_.tf(); }
  void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                Eigen::Ref<Eigen::VectorXd> a) const override {
    prior_.Evaluate(t, q, v, a);
  }

 private:
  CubicPrior prior_;
};

/// A wrong plan: q and v of `base`, but its acceleration scaled by `factor`.
class ScaledAccelerationTrajectory : public Trajectory {
 public:
  ScaledAccelerationTrajectory(const Trajectory& base, double factor)
      : base_(base), factor_(factor) {}
  int nv() const override { return base_.nv(); }
  double tf() const override { return base_.tf(); }
  void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                Eigen::Ref<Eigen::VectorXd> a) const override {
    base_.Evaluate(t, q, v, a);
    a *= factor_;
  }

 private:
  const Trajectory& base_;
  double factor_;
};

/// Breaks the Trajectory contract by throwing after `t_throw`: the verifier must not let the
/// exception cross the CVODES (C) boundary.
class ThrowingTrajectory : public Trajectory {
 public:
  ThrowingTrajectory(const Trajectory& base, double t_throw) : base_(base), t_throw_(t_throw) {}
  int nv() const override { return base_.nv(); }
  double tf() const override { return base_.tf(); }
  void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                Eigen::Ref<Eigen::VectorXd> a) const override {
    if (t > t_throw_) throw std::runtime_error("planner exploded");
    base_.Evaluate(t, q, v, a);
  }

 private:
  const Trajectory& base_;
  double t_throw_;
};

/// E = int_0^tf sum r u^2 + v u dt along the plan (u from our RNEA), by composite 5-point
/// Gauss-Legendre on `panels` panels: independent of CVODES.
double ReferenceEnergy(const dynamics::Robot& robot, const Trajectory& plan, int panels = 2000) {
  static const double kNodes[5] = {-0.9061798459386640, -0.5384693101056831, 0.0,
                                   0.5384693101056831, 0.9061798459386640};
  static const double kWeights[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                     0.4786286704993665, 0.2369268850561891};
  const int n = plan.nv();
  dynamics::Data data(robot.model);
  Eigen::VectorXd q(n), v(n), a(n);
  const double h = plan.tf() / panels;
  double energy = 0.0;
  for (int p = 0; p < panels; ++p) {
    const double mid = (p + 0.5) * h;
    for (int k = 0; k < 5; ++k) {
      plan.Evaluate(mid + 0.5 * h * kNodes[k], q, v, a);
      const Eigen::VectorXd& u = dynamics::Rnea(robot.model, data, q, v, a);
      energy +=
          0.5 * h * kWeights[k] * dynamics::ElectricalPower<double>(robot.model, v, u).total();
    }
  }
  return energy;
}

struct Timed {
  Verification result;
  double seconds;
};

Timed TimedVerify(const dynamics::Robot& robot, const Trajectory& plan,
                  const VerificationOptions& options = {}) {
  const auto start = std::chrono::steady_clock::now();
  Verification result = VerifyBySimulation(robot, plan, options);
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  return {result, elapsed.count()};
}

Eigen::VectorXd Vec(std::initializer_list<double> values) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(values.size()));
  int i = 0;
  for (double x : values) out(i++) = x;
  return out;
}

struct ShippedCase {
  const char* robot;
  Eigen::VectorXd q0, qf;
  double tf;
  double tolerance;  ///< on terminal position error and max deviation, rad
};

TEST(VerifyBySimulation, CubicPlansOfShippedRobotsAreReproduced) {
  const ShippedCase cases[] = {
      {"pendulum", Vec({0.0}), Vec({0.7}), 1.2, 1e-6},
      {"scara", Vec({0.0, 0.3}), Vec({1.0, 1.2}), 3.0, 1e-6},
      {"ur5e", Vec({0.0, -1.57, 1.57, -1.57, -1.57, 0.0}), Vec({0.8, -1.0, 1.0, -2.0, -1.2, 0.5}),
       2.5, 1e-5},
  };
  for (const ShippedCase& c : cases) {
    SCOPED_TRACE(c.robot);
    const dynamics::Robot robot = dynamics::LoadRobot(c.robot);
    for (int i = 0; i < robot.model.nv(); ++i) {  // the task is within the limits
      ASSERT_GE(std::min(c.q0(i), c.qf(i)), robot.model.limits[i].lower);
      ASSERT_LE(std::max(c.q0(i), c.qf(i)), robot.model.limits[i].upper);
    }
    const CubicTrajectory plan(c.q0, c.qf, c.tf);
    const Timed timed = TimedVerify(robot, plan);
    const Verification& r = timed.result;
    ASSERT_TRUE(r.integrated) << r.message;
    EXPECT_TRUE(r.message.empty()) << r.message;
    EXPECT_LE(r.terminal_position_error, c.tolerance);
    EXPECT_LE(r.terminal_velocity_error, 10 * c.tolerance);
    EXPECT_LE(r.max_deviation, c.tolerance);
    EXPECT_GE(r.max_deviation, r.terminal_position_error);
    EXPECT_GT(r.steps, 0);
    const double reference = ReferenceEnergy(robot, plan);
    EXPECT_NEAR(r.energy_j, reference, 1e-6 * std::abs(reference));
    // The windowed replay: windows of at most 1 s, and it passes against the plan's energy.
    EXPECT_EQ(r.windows, static_cast<int>(std::ceil(c.tf / VerificationOptions{}.window_s)));
    EXPECT_TRUE(r.passed) << r.failure;
    EXPECT_LE(r.window_position_error, c.tolerance);
    const Verification with_energy = VerifyBySimulation(robot, plan, {}, reference);
    EXPECT_TRUE(with_energy.passed) << with_energy.failure;
    const Verification wrong_energy = VerifyBySimulation(robot, plan, {}, 1.01 * reference);
    EXPECT_FALSE(wrong_energy.passed);
    EXPECT_NE(wrong_energy.failure.find("differs from the planned"), std::string::npos)
        << wrong_energy.failure;
    std::printf(
        "[ verifier ] %-8s |dq(tf)| %.2e  |dv(tf)| %.2e  max dev %.2e  E %.9g J (ref %.9g, rel "
        "%.1e)  steps %ld  %.1f ms\n",
        c.robot, r.terminal_position_error, r.terminal_velocity_error, r.max_deviation, r.energy_j,
        reference, std::abs(r.energy_j - reference) / std::abs(reference), r.steps,
        1e3 * timed.seconds);
  }
}

TEST(VerifyBySimulation, CubicOnAFreeInertiaHasTheClosedFormEnergy) {
  // For the cubic, a = dq (6 - 12 xi) / tf^2, so int u^2 dt = 12 I^2 dq^2 / tf^3 and the
  // mechanical part int v u dt = I (v(tf)^2 - v(0)^2) / 2 = 0: E = 12 r I^2 dq^2 / tf^3.
  const double izz = 0.5, r = 2.0, dq = 1.3, tf = 1.5;
  const dynamics::Robot robot = test::FreeInertiaRobot(izz, R"({"r": 2.0})");
  const CubicTrajectory plan(Vec({-0.4}), Vec({-0.4 + dq}), tf);
  const Verification v = VerifyBySimulation(robot, plan);
  ASSERT_TRUE(v.integrated) << v.message;
  const double expected = 12.0 * r * izz * izz * dq * dq / (tf * tf * tf);
  EXPECT_NEAR(v.energy_j, expected, 1e-8 * expected);
  EXPECT_LE(v.terminal_position_error, 1e-8);
  EXPECT_LE(v.max_deviation, 1e-8);
}

TEST(VerifyBySimulation, ReflectedRotorInertiaIsSimulated) {
  // r = R_a / (k_t N)^2 = 0.4 / (0.05 * 20)^2 = 0.4; I = izz + J_m N^2 = 0.5 + 1e-3 * 400 = 0.9.
  const double izz = 0.5, dq = 0.9, tf = 2.0;
  const dynamics::Robot robot = test::FreeInertiaRobot(
      izz, R"({"armature_resistance_ohm": 0.4, "torque_constant_nm_per_a": 0.05,
                           "gear_ratio": 20, "rotor_inertia_kgm2": 1e-3})");
  ASSERT_NEAR(robot.model.actuators[0].reflected_inertia, 0.4, 1e-15);
  ASSERT_NEAR(robot.model.actuators[0].r, 0.4, 1e-15);
  const CubicTrajectory plan(Vec({0.1}), Vec({0.1 + dq}), tf);
  const Verification v = VerifyBySimulation(robot, plan);
  ASSERT_TRUE(v.integrated) << v.message;
  const double inertia = 0.9, expected = 12.0 * 0.4 * inertia * inertia * dq * dq / (tf * tf * tf);
  EXPECT_NEAR(v.energy_j, expected, 1e-8 * expected);
  EXPECT_LE(v.terminal_position_error, 1e-8);
}

TEST(VerifyBySimulation, InconsistentPlansFail) {
  for (const char* name : {"pendulum", "scara"}) {
    SCOPED_TRACE(name);
    const dynamics::Robot robot = dynamics::LoadRobot(name);
    const int n = robot.model.nv();
    const CubicTrajectory good(Eigen::VectorXd::Constant(n, 0.2), Eigen::VectorXd::Constant(n, 1.0),
                               1.5);
    const ScaledAccelerationTrajectory wrong(good, 1.1);
    const Verification v = VerifyBySimulation(robot, wrong);
    ASSERT_TRUE(v.integrated) << v.message;  // it simulates fine: it just does not arrive
    EXPECT_GT(v.terminal_position_error, 1e-3);
    EXPECT_GT(v.max_deviation, 1e-3);
    EXPECT_FALSE(v.passed);
    EXPECT_GT(v.window_position_error, 1e-4);
    EXPECT_NE(v.failure.find("rad from the plan"), std::string::npos) << v.failure;
    std::printf("[ verifier ] %-8s wrong plan (1.1 a): |dq(tf)| %.3e  |dv(tf)| %.3e\n", name,
                v.terminal_position_error, v.terminal_velocity_error);
  }
}

TEST(VerifyBySimulation, LongHorizonOptimaPassTheWindowedReplayOnly) {
  // An unstable arm amplifies the open-loop replay's integration error over a long horizon;
  // windows that restart from the plan check the same dynamics without that amplification.
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  const Task task{Vec({0, -1.5, 1.2, -1.2, -1.57, 0}), Vec({3, -0.5, -1.2, 1.0, 1.57, 3}), 20.0};
  const MinEnergyOracle oracle(robot);
  const OracleSolution s = oracle.Solve(task);
  ASSERT_TRUE(s.converged()) << ToString(s.status) << ": " << s.message;
  const Verification& v = s.verification;
  EXPECT_TRUE(v.passed) << v.failure;
  EXPECT_EQ(v.windows, 20);
  EXPECT_LE(v.window_position_error, 1e-6);
  EXPECT_NEAR(v.windowed_energy_j, s.energy.energy_j, 1e-6 * std::abs(s.energy.energy_j));
  EXPECT_GT(v.terminal_position_error, 1e-3);  // the open loop has drifted away
  std::printf("[ verifier ] ur5e tf 20 s: windowed end error %.2e rad, open loop %.2e rad\n",
              v.window_position_error, v.terminal_position_error);
}

TEST(VerifyBySimulation, PlanThatDoesNotStartAtRestDeviates) {
  // The simulation starts from (q(0), 0): a plan moving at t = 0 is not reproduced.
  const dynamics::Robot robot = dynamics::LoadRobot("pendulum");
  const CubicTrajectory cubic(Vec({0.0}), Vec({0.7}), 1.2);
  class Shifted : public Trajectory {  // the cubic's second half, restarted at t = 0
   public:
    explicit Shifted(const CubicTrajectory& c) : c_(c) {}
    int nv() const override { return 1; }
    double tf() const override { return 0.5 * c_.tf(); }
    void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                  Eigen::Ref<Eigen::VectorXd> a) const override {
      c_.Evaluate(t + 0.5 * c_.tf(), q, v, a);
    }

   private:
    const CubicTrajectory& c_;
  } shifted(cubic);
  const Verification v = VerifyBySimulation(robot, shifted);
  ASSERT_TRUE(v.integrated) << v.message;
  EXPECT_GT(v.terminal_position_error, 1e-2);
}

TEST(VerifyBySimulation, NumericalFailuresAreReportedNotThrown) {
  const dynamics::Robot robot = dynamics::LoadRobot("scara");
  const CubicTrajectory plan(Vec({0.0, 0.3}), Vec({1.0, 1.2}), 3.0);

  VerificationOptions tiny_budget;
  tiny_budget.max_steps = 5;
  const Verification budget = VerifyBySimulation(robot, plan, tiny_budget);
  EXPECT_FALSE(budget.integrated);
  EXPECT_NE(budget.message.find("CV_TOO_MUCH_WORK"), std::string::npos) << budget.message;
  EXPECT_NE(budget.message.find("t = "), std::string::npos) << budget.message;
  EXPECT_LE(budget.steps, 5);
  EXPECT_FALSE(budget.terminal_position_error <= 1e-6);  // a failure never looks like a pass
  EXPECT_FALSE(budget.passed);
  EXPECT_NE(budget.failure.find("failed"), std::string::npos) << budget.failure;

  const ThrowingTrajectory throwing(plan, 1.0);
  Verification thrown;
  ASSERT_NO_THROW(thrown = VerifyBySimulation(robot, throwing));
  EXPECT_FALSE(thrown.integrated);
  EXPECT_NE(thrown.message.find("planner exploded"), std::string::npos) << thrown.message;
  EXPECT_NE(thrown.message.find("CV_"), std::string::npos) << thrown.message;
  std::printf("[ verifier ] failure messages:\n  %s\n  %s\n", budget.message.c_str(),
              thrown.message.c_str());
}

void ExpectInvalidArgument(const dynamics::Robot& robot, const Trajectory& plan,
                           const VerificationOptions& options, const std::string& needle) {
  try {
    VerifyBySimulation(robot, plan, options);
    FAIL() << "no exception; expected one mentioning '" << needle << "'";
  } catch (const ecotraj::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(VerifyBySimulation, RefusesBadInput) {
  const dynamics::Robot robot = dynamics::LoadRobot("scara");
  const CubicTrajectory plan(Vec({0.0, 0.3}), Vec({1.0, 1.2}), 3.0);
  const CubicTrajectory one_joint(Vec({0.0}), Vec({1.0}), 3.0);
  ExpectInvalidArgument(robot, one_joint, {}, "nv");

  std::string error;
  EXPECT_TRUE(VerificationOptions{}.IsValid(&error));
  const double nan = std::nan("");
  test::ExpectEachRefused<VerificationOptions>(
      {
          {"relative_tolerance", [](auto* o) { o->relative_tolerance = 0.0; }},
          {"relative_tolerance", [&](auto* o) { o->relative_tolerance = nan; }},
          {"absolute_tolerance", [](auto* o) { o->absolute_tolerance = -1e-12; }},
          {"absolute_tolerance", [](auto* o) { o->absolute_tolerance = INFINITY; }},
          {"deviation_samples", [](auto* o) { o->deviation_samples = 0; }},
          {"max_steps", [](auto* o) { o->max_steps = 0; }},
          {"window_s", [](auto* o) { o->window_s = 0.0; }},
          {"window_s", [&](auto* o) { o->window_s = nan; }},
          {"tolerances", [](auto* o) { o->position_tolerance_rad = -1.0; }},
          {"tolerances", [&](auto* o) { o->energy_tolerance = nan; }},
      },
      [&](const VerificationOptions& options, const std::string& field) {
        ExpectInvalidArgument(robot, plan, options, field);
      });
  const CubicTrajectory zero_time(Vec({0.0, 0.3}), Vec({1.0, 1.2}), 0.0);
  ExpectInvalidArgument(robot, zero_time, {}, "tf");
}

}  // namespace
}  // namespace ecotraj::ocp
