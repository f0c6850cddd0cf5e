// The minimum-energy oracle: closed-form optima (pure inertia: the cubic; viscous friction: the
// cosh/sinh Euler-Lagrange solution), optimality and resolution-independence on the shipped
// robots with verification by simulation, warm starts, and refusal of bad input.
// (Over 500 lines: the known-answer optima, the shipped-robot properties and the option checks
// share the oracle fixtures.)
#include "ecotraj/ocp/min_energy_problem.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/bspline.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/residual_spline.h"
#include "ecotraj/ocp/verifier.h"
#include "tests/common/errors.h"
#include "tests/common/options.h"
#include "tests/common/robots.h"

namespace ecotraj::ocp {
namespace {

using Status = SolveStatus;

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Task OneJointTask(double q0, double qf, double tf) {
  Task task;
  task.q0 = Eigen::VectorXd::Constant(1, q0);
  task.qf = Eigen::VectorXd::Constant(1, qf);
  task.tf = tf;
  return task;
}

double RelativeDifference(double a, double b) { return std::abs(a - b) / std::abs(b); }

// ---------------------------------------------------------------------------------------------
// a) Pure inertia: E = r I^2 int a^2 dt (the mechanical part integrates to zero), minimised by the
// cubic, E = 12 r I^2 dq^2 / tf^3.

TEST(MinEnergyOracle, PureInertiaOptimumIsTheCubicPrior) {
  const double izz = 0.7, r = 1.5, q0 = -0.3, dq = 1.2, tf = 1.3;
  const dynamics::Robot robot = test::FreeInertiaRobot(izz, R"({"r": 1.5})");
  ASSERT_EQ(robot.model.gravity.norm(), 0.0);
  const Task task = OneJointTask(q0, q0 + dq, tf);
  const double expected = 12.0 * r * izz * izz * dq * dq / (tf * tf * tf);
  struct Resolution {
    int degree, segments;
  };
  for (const Resolution res :
       {Resolution{5, 12}, Resolution{3, 4}, Resolution{7, 20}, Resolution{4, 9}}) {
    SCOPED_TRACE(testing::Message() << "degree " << res.degree << " segments " << res.segments);
    OracleOptions options;
    options.degree = res.degree;
    options.segments = res.segments;
    const MinEnergyOracle oracle(robot, options);
    const OracleSolution s = oracle.Solve(task);
    EXPECT_EQ(s.status, Status::kConverged) << s.message;
    EXPECT_TRUE(s.converged());
    ASSERT_TRUE(s.trajectory);
    const double max_free = s.trajectory->FreeCoefficients().cwiseAbs().maxCoeff();
    EXPECT_LT(max_free, 1e-8);
    EXPECT_NEAR(s.energy.energy_j, expected, 1e-9 * expected);
    EXPECT_NEAR(s.prior_energy.energy_j, expected, 1e-9 * expected);
    EXPECT_NEAR(s.energy.mechanical_j, 0.0, 1e-9 * expected);
    EXPECT_NEAR(s.saving(), 0.0, 1e-9);
    std::printf(
        "[ oracle ] pure inertia p=%d m=%-2d: %s in %d it, max|c| %.1e, E %.12g J (exact %.12g, "
        "rel %.1e)\n",
        res.degree, res.segments, ToString(s.status), s.iterations, max_free, s.energy.energy_j,
        expected, RelativeDifference(s.energy.energy_j, expected));
  }
}

// ---------------------------------------------------------------------------------------------
// b) Viscous friction only: E = int r I^2 a^2 + (r f_v^2 + f_v) v^2 dt (cross and kinetic terms
// integrate to zero), Euler-Lagrange r I^2 q'''' = (r f_v^2 + f_v) q'', so
// q = A + B t + C cosh(lambda t) + D sinh(lambda t).

struct ClosedForm {
  double lambda, A, B, C, D;
  double q(double t) const {
    return A + B * t + C * std::cosh(lambda * t) + D * std::sinh(lambda * t);
  }
  double v(double t) const {
    return B + lambda * (C * std::sinh(lambda * t) + D * std::cosh(lambda * t));
  }
  double a(double t) const {
    return lambda * lambda * (C * std::cosh(lambda * t) + D * std::sinh(lambda * t));
  }
};

ClosedForm ViscousOptimum(double inertia, double fv, double r, double q0, double qf, double tf) {
  ClosedForm c;
  c.lambda = std::sqrt((r * fv * fv + fv) / (r * inertia * inertia));
  const double l = c.lambda, ch = std::cosh(l * tf), sh = std::sinh(l * tf);
  Eigen::Matrix4d m;
  Eigen::Vector4d rhs;
  m << 1, 0, 1, 0,           // q(0) = q0
      1, tf, ch, sh,         // q(tf) = qf
      0, 1, 0, l,            // v(0) = 0
      0, 1, l * sh, l * ch;  // v(tf) = 0
  rhs << q0, qf, 0, 0;
  const Eigen::Vector4d x = m.fullPivLu().solve(rhs);
  c.A = x(0);
  c.B = x(1);
  c.C = x(2);
  c.D = x(3);
  return c;
}

/// int_0^tf r u^2 + v u dt, u = I a + f_v v, by composite 16-point Gauss-Legendre.
double ClosedFormEnergy(const ClosedForm& c, double inertia, double fv, double r, double tf) {
  std::vector<double> x, w;
  GaussLegendre01(16, &x, &w);
  const int panels = 200;
  const double h = tf / panels;
  double e = 0;
  for (int p = 0; p < panels; ++p) {
    for (int k = 0; k < 16; ++k) {
      const double t = (p + x[k]) * h;
      const double u = inertia * c.a(t) + fv * c.v(t);
      e += h * w[k] * (r * u * u + c.v(t) * u);
    }
  }
  return e;
}

void CheckViscousOptimum(const OracleOptions& options, const char* label) {
  const double inertia = 1.0, fv = 2.0, r = 1.0, tf = 2.0, q0 = 0.2, dq = 1.0;
  const dynamics::Robot robot =
      test::FreeInertiaRobot(inertia, R"({"r": 1.0, "viscous_friction_nms": 2.0})");
  const Task task = OneJointTask(q0, q0 + dq, tf);
  const ClosedForm exact = ViscousOptimum(inertia, fv, r, q0, q0 + dq, tf);
  // The closed form satisfies its boundary conditions.
  ASSERT_NEAR(exact.q(0), q0, 1e-12);
  ASSERT_NEAR(exact.q(tf), q0 + dq, 1e-12);
  ASSERT_NEAR(exact.v(0), 0.0, 1e-12);
  ASSERT_NEAR(exact.v(tf), 0.0, 1e-12);
  const double exact_energy = ClosedFormEnergy(exact, inertia, fv, r, tf);
  // The cubic's energy in closed form: 12 r I^2 dq^2 / tf^3 + (r f_v^2 + f_v) 6 dq^2 / (5 tf).
  const double cubic_energy = 12 * r * inertia * inertia * dq * dq / std::pow(tf, 3) +
                              (r * fv * fv + fv) * 1.2 * dq * dq / tf;

  const auto start = std::chrono::steady_clock::now();
  const MinEnergyOracle oracle(robot, options);
  const OracleSolution s = oracle.Solve(task);
  const double seconds = Seconds(start);
  ASSERT_EQ(s.status, Status::kConverged) << s.message;
  EXPECT_NEAR(s.prior_energy.energy_j, cubic_energy, 1e-9 * cubic_energy);

  double max_q_error = 0, max_v_error = 0, max_deviation_from_cubic = 0;
  Eigen::VectorXd q(1), v(1), a(1);
  const CubicPrior prior(task.q0, task.qf, tf);
  Eigen::VectorXd pq(1), pv(1), pa(1);
  for (int k = 0; k < 200; ++k) {
    const double t = tf * (k + 0.5) / 200;
    s.trajectory->Evaluate(t, q, v, a);
    prior.Evaluate(t, pq, pv, pa);
    max_q_error = std::max(max_q_error, std::abs(q(0) - exact.q(t)));
    max_v_error = std::max(max_v_error, std::abs(v(0) - exact.v(t)));
    max_deviation_from_cubic = std::max(max_deviation_from_cubic, std::abs(exact.q(t) - pq(0)));
  }
  // The optimum differs visibly from the cubic, and the oracle finds it.
  EXPECT_GT(max_deviation_from_cubic, 1e-2);
  EXPECT_GT(1 - exact_energy / cubic_energy, 0.01);
  EXPECT_LE(max_q_error, 1e-6);
  EXPECT_NEAR(s.energy.energy_j, exact_energy, 1e-6 * exact_energy);
  std::printf(
      "[ oracle ] viscous (%s): lambda %.4f, %s in %d it (%.1f ms), max|q - q*| %.2e, max|v - "
      "v*| %.2e, |q* - cubic| %.3f\n"
      "           E %.10g J, closed form %.10g J (rel %.1e), cubic %.10g J (saving %.2f%%)\n",
      label, exact.lambda, ToString(s.status), s.iterations, 1e3 * seconds, max_q_error,
      max_v_error, max_deviation_from_cubic, s.energy.energy_j, exact_energy,
      RelativeDifference(s.energy.energy_j, exact_energy), cubic_energy, 100 * s.saving());
}

TEST(MinEnergyOracle, ViscousFrictionOptimumMatchesEulerLagrange) {
  CheckViscousOptimum(OracleOptions{}, "default options");
}

// The same known answer with the solver run to tight tolerances: separates the formulation's
// accuracy (spline space, quadrature) from where the default tolerances stop the solver.
TEST(MinEnergyOracle, ViscousFrictionOptimumMatchesEulerLagrangeTightTolerances) {
  OracleOptions tight;
  tight.function_tolerance = 1e-14;
  tight.gradient_tolerance = 1e-14;
  tight.parameter_tolerance = 1e-14;
  CheckViscousOptimum(tight, "tolerances 1e-14");
}

// ---------------------------------------------------------------------------------------------
// c) Shipped robots.

struct ShippedCase {
  const char* robot;
  Eigen::VectorXd lo, hi;  ///< box for q0 and qf
  double tf_lo, tf_hi;
  int tasks;
  double terminal_tolerance;  ///< rad
};

std::vector<ShippedCase> ShippedCases() {
  Eigen::VectorXd home(6);
  home << 0.0, -1.57, 1.57, -1.57, -1.57, 0.0;
  return {
      {"pendulum", Eigen::VectorXd::Constant(1, -M_PI / 4), Eigen::VectorXd::Constant(1, M_PI / 4),
       1.0, 1.5, 3, 1e-4},
      {"scara", Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(M_PI, 0.75 * M_PI), 2.5, 3.5, 3, 1e-4},
      {"ur5e", home.array() - 1.0, home.array() + 1.0, 2.5, 3.0, 2, 1e-3},
  };
}

Task RandomTask(const ShippedCase& c, std::mt19937& rng) {
  const int n = static_cast<int>(c.lo.size());
  Task task;
  task.q0.resize(n);
  task.qf.resize(n);
  for (int i = 0; i < n; ++i) {
    task.q0(i) = std::uniform_real_distribution<double>(c.lo(i), c.hi(i))(rng);
    task.qf(i) = std::uniform_real_distribution<double>(c.lo(i), c.hi(i))(rng);
  }
  task.tf = std::uniform_real_distribution<double>(c.tf_lo, c.tf_hi)(rng);
  return task;
}

std::string Describe(const Task& task) {
  std::string out = "q0 [";
  char buf[64];
  for (int i = 0; i < task.q0.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.4f", i ? " " : "", task.q0(i));
    out += buf;
  }
  out += "] qf [";
  for (int i = 0; i < task.qf.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.4f", i ? " " : "", task.qf(i));
    out += buf;
  }
  std::snprintf(buf, sizeof buf, "] tf %.4f", task.tf);
  return out + buf;
}

TEST(MinEnergyOracle, ShippedRobotsOptimalResolvedAndVerified) {
  const unsigned seed = 20240611;
  for (const ShippedCase& c : ShippedCases()) {
    const dynamics::Robot robot = dynamics::LoadRobot(c.robot);
    const MinEnergyOracle oracle(robot);
    OracleOptions fine_options;
    fine_options.segments = 2 * oracle.options().segments;
    const MinEnergyOracle fine(robot, fine_options);
    std::mt19937 rng(seed);
    for (int t = 0; t < c.tasks; ++t) {
      const Task task = RandomTask(c, rng);
      std::string why;
      ASSERT_TRUE(CheckTask(robot.model, task, &why)) << why;
      SCOPED_TRACE(testing::Message()
                   << c.robot << " seed " << seed << " task " << t << ": " << Describe(task));

      auto start = std::chrono::steady_clock::now();
      const OracleSolution s = oracle.Solve(task);
      const double solve_ms = 1e3 * Seconds(start);
      ASSERT_EQ(s.status, Status::kConverged) << s.message;
      ASSERT_TRUE(s.trajectory);
      const double e = s.energy.energy_j;
      EXPECT_TRUE(s.energy.converged);
      EXPECT_LE(e, s.prior_energy.energy_j);

      // Boundary-preserving random perturbations of the optimum never do better.
      const Eigen::MatrixXd free = s.trajectory->FreeCoefficients();
      std::normal_distribution<double> normal(0.0, 1.0);
      std::uniform_real_distribution<double> log_scale(std::log(1e-3), std::log(1e-2));
      double min_increase = std::numeric_limits<double>::infinity();
      int worse = 0;
      for (int p = 0; p < 100; ++p) {
        const double scale = std::exp(log_scale(rng));
        Eigen::MatrixXd perturbed = free;
        for (int i = 0; i < perturbed.size(); ++i) perturbed(i) += scale * normal(rng);
        ResidualSplineTrajectory candidate(task, oracle.options().degree,
                                           oracle.options().segments);
        candidate.SetFreeCoefficients(perturbed);
        const double ep = EvaluateEnergy(robot.model, candidate, oracle.options().energy).energy_j;
        min_increase = std::min(min_increase, (ep - e) / std::abs(e));
        if (ep < e) {
          ++worse;
          ADD_FAILURE() << "perturbation " << p << " (scale " << scale << ") has E " << ep
                        << " < optimum " << e;
        }
      }

      // Doubling the resolution hardly changes the energy.
      start = std::chrono::steady_clock::now();
      const OracleSolution f = fine.Solve(task);
      const double fine_ms = 1e3 * Seconds(start);
      EXPECT_EQ(f.status, Status::kConverged) << f.message;
      const double resolution_change = RelativeDifference(f.energy.energy_j, e);
      EXPECT_LT(resolution_change, 1e-3) << "E(m=12) " << e << " E(m=24) " << f.energy.energy_j;

      // The plan is reproduced by simulation, with the same energy.
      start = std::chrono::steady_clock::now();
      const Verification ver = VerifyBySimulation(robot, *s.trajectory);
      const double verify_ms = 1e3 * Seconds(start);
      ASSERT_TRUE(ver.integrated) << ver.message;
      EXPECT_LE(ver.terminal_position_error, c.terminal_tolerance);
      EXPECT_NEAR(ver.energy_j, e, 1e-4 * std::abs(e));

      std::printf(
          "[ oracle ] %-8s task %d: %s in %2d it (%.0f ms), E %.8g J, prior %.8g J (saving "
          "%.2f%%)\n"
          "           100 perturbations: min (E_p - E)/|E| %.2e (%d better); m=24: E %.8g J (rel "
          "%.1e, %d it, %.0f ms)\n"
          "           sim: |dq(tf)| %.2e, max dev %.2e, E_sim %.8g J (rel %.1e), %.0f ms\n",
          c.robot, t, ToString(s.status), s.iterations, solve_ms, e, s.prior_energy.energy_j,
          100 * s.saving(), min_increase, worse, f.energy.energy_j, resolution_change, f.iterations,
          fine_ms, ver.terminal_position_error, ver.max_deviation, ver.energy_j,
          RelativeDifference(ver.energy_j, e), verify_ms);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// d) Warm start from the previous solution.

TEST(MinEnergyOracle, WarmStartFromTheSolutionConvergesImmediately) {
  const unsigned seed = 77;
  for (const ShippedCase& c : ShippedCases()) {
    const dynamics::Robot robot = dynamics::LoadRobot(c.robot);
    const MinEnergyOracle oracle(robot);
    std::mt19937 rng(seed);
    const Task task = RandomTask(c, rng);
    SCOPED_TRACE(testing::Message() << c.robot << " seed " << seed << ": " << Describe(task));
    const OracleSolution cold = oracle.Solve(task);
    ASSERT_EQ(cold.status, Status::kConverged) << cold.message;

    const OracleSolution from_trajectory = oracle.Solve(task, *cold.trajectory);
    EXPECT_EQ(from_trajectory.status, Status::kConverged) << from_trajectory.message;
    EXPECT_LE(from_trajectory.iterations, 3);
    EXPECT_NEAR(from_trajectory.energy.energy_j, cold.energy.energy_j,
                1e-8 * std::abs(cold.energy.energy_j));

    const OracleSolution from_coefficients =
        oracle.SolveFromCoefficients(task, cold.trajectory->FreeCoefficients());
    EXPECT_EQ(from_coefficients.status, Status::kConverged) << from_coefficients.message;
    EXPECT_LE(from_coefficients.iterations, 3);
    EXPECT_NEAR(from_coefficients.energy.energy_j, cold.energy.energy_j,
                1e-8 * std::abs(cold.energy.energy_j));
    // The warm start begins at the optimum: the initial cost is (nearly) the final cost.
    EXPECT_NEAR(from_coefficients.initial_cost, cold.final_cost, 1e-8 * cold.final_cost);

    std::printf(
        "[ oracle ] warm %-8s: cold %d it, E %.12g J; from trajectory %d it, E rel %.1e; from "
        "coefficients %d it, E rel %.1e\n",
        c.robot, cold.iterations, cold.energy.energy_j, from_trajectory.iterations,
        RelativeDifference(from_trajectory.energy.energy_j, cold.energy.energy_j),
        from_coefficients.iterations,
        RelativeDifference(from_coefficients.energy.energy_j, cold.energy.energy_j));
  }
}

// ---------------------------------------------------------------------------------------------
// e) Bad input.

template <typename F>
void ExpectInvalidArgument(F&& call, const std::string& needle) {
  test::ExpectErrorMentioning<ecotraj::InvalidArgument>(call, {needle}, "ecotraj::InvalidArgument");
}

TEST(MinEnergyOracle, RefusesBadTasks) {
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  const MinEnergyOracle oracle(robot);
  Task good;
  good.q0.resize(6);
  good.q0 << 0.0, -1.57, 1.57, -1.57, -1.57, 0.0;
  good.qf = good.q0 + Eigen::VectorXd::Constant(6, 0.3);
  good.tf = 2.5;
  const int num_free = oracle.options().segments + oracle.options().degree - 4;
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(6, num_free);
  const ResidualSplineTrajectory warm(good, oracle.options().degree, oracle.options().segments);
  const double nan = std::numeric_limits<double>::quiet_NaN();

  struct Bad {
    Task task;
    std::string needle;
  };
  std::vector<Bad> bad;
  auto with = [&](auto set, const std::string& needle) {
    Task t = good;
    set(t);
    bad.push_back({t, needle});
  };
  with([](Task& t) { t.q0 = Eigen::VectorXd::Zero(5); }, "q0 has 5 entries, the ur5e has 6 joints");
  with([](Task& t) { t.qf = Eigen::VectorXd::Zero(7); }, "qf has 7 entries");
  with([&](Task& t) { t.q0(1) = nan; }, "is not finite");
  with([&](Task& t) { t.qf(4) = std::numeric_limits<double>::infinity(); }, "is not finite");
  with([](Task& t) { t.tf = 0.0; }, "tf");
  with([](Task& t) { t.tf = -2.0; }, "tf");
  with([&](Task& t) { t.tf = nan; }, "tf");
  with([](Task& t) { t.tf = std::numeric_limits<double>::infinity(); }, "tf");
  with([](Task& t) { t.qf(2) = 3.5; }, "above the upper limit");
  with([](Task& t) { t.qf(2) = 3.5; }, "elbow_joint");
  with([](Task& t) { t.q0(2) = -3.3; }, "below the lower limit");
  for (const Bad& b : bad) {
    SCOPED_TRACE(b.needle);
    ExpectInvalidArgument([&] { oracle.Solve(b.task); }, b.needle);
    ExpectInvalidArgument([&] { oracle.SolveFromCoefficients(b.task, zero); }, b.needle);
    if (b.task.tf == good.tf) {  // a warm start of another tf is refused for that reason
      ExpectInvalidArgument([&] { oracle.Solve(b.task, warm); }, b.needle);
    }
  }

  // Initial coefficients of the wrong shape or not finite; a warm start of another task.
  ExpectInvalidArgument([&] { oracle.SolveFromCoefficients(good, Eigen::MatrixXd::Zero(6, 3)); },
                        "initial coefficients");
  ExpectInvalidArgument(
      [&] { oracle.SolveFromCoefficients(good, Eigen::MatrixXd::Zero(5, num_free)); },
      "initial coefficients");
  Eigen::MatrixXd with_nan = zero;
  with_nan(3, 4) = nan;
  ExpectInvalidArgument([&] { oracle.SolveFromCoefficients(good, with_nan); },
                        "initial coefficients");
  Task other_tf = good;
  other_tf.tf = 3.0;
  const ResidualSplineTrajectory other_warm(other_tf, 5, 12);
  ExpectInvalidArgument([&] { oracle.Solve(good, other_warm); }, "warm start");
  Task one_joint;
  one_joint.q0 = Eigen::VectorXd::Zero(1);
  one_joint.qf = Eigen::VectorXd::Ones(1);
  one_joint.tf = good.tf;
  const ResidualSplineTrajectory small_warm(one_joint, 5, 12);
  ExpectInvalidArgument([&] { oracle.Solve(good, small_warm); }, "warm start");
}

TEST(MinEnergyOracle, RefusesInvalidOptions) {
  const dynamics::Robot robot = dynamics::LoadRobot("pendulum");
  std::string error;
  EXPECT_TRUE(OracleOptions{}.IsValid(&error)) << error;
  EXPECT_TRUE(OracleOptions{}.IsValid(nullptr));
  test::ExpectEachRefused<OracleOptions>(
      {
          {"degree", [](auto* o) { o->degree = 0; }},
          {"degree", [](auto* o) { o->degree = 8; }},
          {"segments", [](auto* o) { o->segments = 0; }},
          {"segments", [](auto* o) { o->segments = -3; }},
          {"degree", [](auto* o) { o->degree = 1; }},  // v jumps at every knot
          {"segments", [](auto* o) { o->segments = OracleOptions::kMaxSegments + 1; }},
          {"segments + degree", [](auto* o) { o->degree = 2, o->segments = 2; }},
          {"quadrature_points", [](auto* o) { o->quadrature_points = 17; }},
          {"quadrature_points", [](auto* o) { o->quadrature_points = -1; }},
          {"tolerance", [](auto* o) { o->function_tolerance = -1e-12; }},
          {"tolerance", [](auto* o) { o->gradient_tolerance = -1.0; }},
          {"tolerance", [](auto* o) { o->parameter_tolerance = -1e-10; }},
          {"tolerance", [](auto* o) { o->parameter_tolerance = std::nan(""); }},
          {"max_iterations", [](auto* o) { o->max_iterations = -1; }},
          {"max_solver_time_s", [](auto* o) { o->max_solver_time_s = 0.0; }},
          {"num_threads", [](auto* o) { o->num_threads = 0; }},
          {"energy", [](auto* o) { o->energy.initial_intervals = 0; }},
      },
      [&](const OracleOptions& options, const std::string& field) {
        ExpectInvalidArgument(
            [&] {
              const MinEnergyOracle oracle(robot, options);
              (void)oracle;
            },
            field);
      });
  // Boundary values that are valid.
  const auto with = [](auto set) {
    OracleOptions o;
    set(o);
    return o;
  };
  for (const OracleOptions& ok : {with([](auto& o) { o.degree = 2, o.segments = 3; }),
                                  with([](auto& o) { o.segments = OracleOptions::kMaxSegments; }),
                                  with([](auto& o) { o.degree = 7, o.segments = 1; }),
                                  with([](auto& o) { o.quadrature_points = 16; }),
                                  with([](auto& o) { o.max_iterations = 0; }),
                                  with([](auto& o) { o.function_tolerance = 0.0; })}) {
    EXPECT_TRUE(ok.IsValid(&error)) << error;
    EXPECT_NO_THROW({
      const MinEnergyOracle oracle(robot, ok);
      (void)oracle;
    });
  }
}

TEST(MinEnergyOracle, IterationBudgetExhaustedIsNotConvergence) {
  const dynamics::Robot robot = dynamics::LoadRobot("scara");
  Task task;
  task.q0 = Eigen::Vector2d(0.2, 0.3);
  task.qf = Eigen::Vector2d(2.8, 2.0);
  task.tf = 2.7;
  const OracleSolution full = MinEnergyOracle(robot).Solve(task);
  ASSERT_EQ(full.status, Status::kConverged) << full.message;
  ASSERT_GT(full.iterations, 1) << "the task must need more than one iteration";

  OracleOptions one;
  one.max_iterations = 1;
  const OracleSolution s = MinEnergyOracle(robot, one).Solve(task);
  EXPECT_EQ(s.status, Status::kNoConvergence) << s.message;
  EXPECT_NE(s.status, Status::kConverged);
  EXPECT_FALSE(s.converged());
  EXPECT_STREQ(ToString(s.status), "no_convergence");
  EXPECT_LE(s.iterations, 1);
  ASSERT_TRUE(s.trajectory);  // the last iterate is still reported
  EXPECT_TRUE(std::isfinite(s.energy.energy_j));
  EXPECT_GE(s.energy.energy_j, full.energy.energy_j);

  OracleOptions none;
  none.max_iterations = 0;
  const OracleSolution z = MinEnergyOracle(robot, none).Solve(task);
  EXPECT_EQ(z.status, Status::kNoConvergence) << z.message;
  EXPECT_FALSE(z.converged());
  EXPECT_EQ(z.iterations, 0) << "no Levenberg-Marquardt iteration was allowed";
  EXPECT_EQ(z.trajectory->FreeCoefficients().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_NEAR(z.energy.energy_j, z.prior_energy.energy_j,
              1e-12 * std::abs(z.prior_energy.energy_j));

  EXPECT_STREQ(ToString(Status::kConverged), "converged");
  EXPECT_STREQ(ToString(Status::kFailed), "failed");
  std::printf(
      "[ oracle ] budget: full solve %d it (E %.8g J); max_iterations=1: %s, %d it, E %.8g J "
      "(\"%s\"); max_iterations=0: %s, %d it\n",
      full.iterations, full.energy.energy_j, ToString(s.status), s.iterations, s.energy.energy_j,
      s.message.c_str(), ToString(z.status), z.iterations);
}

}  // namespace
}  // namespace ecotraj::ocp
