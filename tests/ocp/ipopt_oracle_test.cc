// The IPOPT peer of the oracle (ocp/ipopt/ipopt_oracle.h): the transcription's analytic
// derivatives against finite differences (numeric twins, built with or without IPOPT), the
// spline the solution is returned as, known answers (pure inertia: the cubic; viscous friction:
// the cosh/sinh Euler-Lagrange optimum), agreement with the Ceres oracle, an infeasible task
// reported by its status, and refusal of bad input. Without IPOPT the solver tests are skipped
// and the constructor must refuse.
#include "ecotraj/ocp/ipopt/ipopt_oracle.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/common/task_sampler.h"
#include "ecotraj/ocp/bspline.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/ipopt/transcription.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/residual_spline.h"
#include "tests/common/errors.h"
#include "tests/common/robots.h"

namespace ecotraj::ocp {
namespace {

using ipopt_detail::Transcription;

#define SKIP_WITHOUT_IPOPT() \
  if (!IpoptAvailable()) GTEST_SKIP() << "built without IPOPT (ECOTRAJ_IPOPT off)"

Task OneJointTask(double q0, double qf, double tf) {
  Task task;
  task.q0 = Eigen::VectorXd::Constant(1, q0);
  task.qf = Eigen::VectorXd::Constant(1, qf);
  task.tf = tf;
  return task;
}

Task Ur5eTask() {
  Task task;
  task.q0.resize(6);
  task.q0 << 0.0, -1.57, 1.57, -1.57, -1.57, 0.0;
  task.qf = task.q0 + Eigen::VectorXd::Constant(6, 0.3);
  task.tf = 2.5;
  return task;
}

// A random point near a task's prior: the prior's samples plus noise on every variable.
std::vector<double> RandomPoint(Transcription& nlp, const Task& task, std::mt19937& rng) {
  const ResidualSplineTrajectory prior(task, 3, nlp.intervals(), nlp.grading());
  std::vector<double> x = nlp.Sample(prior);
  std::normal_distribution<double> noise(0.0, 0.3);
  for (double& xi : x) xi += noise(rng);
  return x;
}

// ---------------------------------------------------------------------------------------------
// a) Numeric twins: gradient, constraint Jacobian and Hessian of the Lagrangian against central
// differences, on random points, for a robot with gravity, viscous and Coulomb friction.

void CheckDerivatives(const dynamics::Robot& robot, const Task& task, bool work_identity,
                      double grading = 0.0) {
  const int intervals = 5;
  Transcription nlp(robot.model, task, intervals, true, 1e-5, work_identity, grading);
  std::mt19937 rng(11);
  const int nx = nlp.num_variables(), m = nlp.num_constraints();
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<double> x = RandomPoint(nlp, task, rng);
    // Gradient of the objective.
    std::vector<double> grad(nx);
    nlp.Gradient(x.data(), grad.data());
    // Jacobian, dense from the triplets.
    std::vector<double> values(nlp.jacobian_rows().size());
    ASSERT_TRUE(nlp.JacobianValues(x.data(), values.data()));
    Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(m, nx);
    for (size_t e = 0; e < values.size(); ++e) {
      jac(nlp.jacobian_rows()[e], nlp.jacobian_cols()[e]) += values[e];
    }
    std::vector<double> gp(m), gm(m);
    double worst_jac = 0.0, worst_grad = 0.0;
    for (int j = 0; j < nx; ++j) {
      const double step = 1e-6 * std::max(1.0, std::abs(x[j])), x0 = x[j];
      double fp, fm;
      x[j] = x0 + step;
      ASSERT_TRUE(nlp.Constraints(x.data(), gp.data()));
      ASSERT_TRUE(nlp.Objective(x.data(), &fp));
      x[j] = x0 - step;
      ASSERT_TRUE(nlp.Constraints(x.data(), gm.data()));
      ASSERT_TRUE(nlp.Objective(x.data(), &fm));
      x[j] = x0;
      for (int c = 0; c < m; ++c) {
        const double fd = (gp[c] - gm[c]) / (2 * step);
        worst_jac = std::max(worst_jac, std::abs(fd - jac(c, j)) / std::max(1.0, std::abs(fd)));
      }
      const double fd = (fp - fm) / (2 * step);
      worst_grad = std::max(worst_grad, std::abs(fd - grad[j]) / std::max(1.0, std::abs(fd)));
    }
    EXPECT_LT(worst_jac, 1e-6) << robot.name;
    EXPECT_LT(worst_grad, 1e-6) << robot.name;

    // Hessian of the Lagrangian sigma f + lambda.g against differences of its analytic gradient
    // sigma grad f + J^T lambda.
    const double sigma = 0.7;
    std::vector<double> lambda(m);
    std::normal_distribution<double> unit(0.0, 1.0);
    for (double& l : lambda) l = unit(rng);
    const Eigen::Map<const Eigen::VectorXd> lam(lambda.data(), m);
    std::vector<double> hv(nlp.hessian_rows().size());
    ASSERT_TRUE(nlp.HessianValues(x.data(), sigma, lambda.data(), hv.data()));
    Eigen::MatrixXd hess = Eigen::MatrixXd::Zero(nx, nx);
    for (size_t e = 0; e < hv.size(); ++e) {
      const int r = nlp.hessian_rows()[e], c = nlp.hessian_cols()[e];
      ASSERT_GE(r, c);  // lower triangle
      hess(r, c) += hv[e];
      if (r != c) hess(c, r) += hv[e];
    }
    auto lagrangian_gradient = [&](const std::vector<double>& at) {
      std::vector<double> g(nx), jv(values.size());
      nlp.Gradient(at.data(), g.data());
      EXPECT_TRUE(nlp.JacobianValues(at.data(), jv.data()));
      Eigen::VectorXd out = sigma * Eigen::Map<const Eigen::VectorXd>(g.data(), nx);
      for (size_t e = 0; e < jv.size(); ++e) {
        out(nlp.jacobian_cols()[e]) += jv[e] * lam(nlp.jacobian_rows()[e]);
      }
      return out;
    };
    double worst_hess = 0.0;
    for (int j = 0; j < nx; ++j) {
      const double step = 1e-6 * std::max(1.0, std::abs(x[j])), x0 = x[j];
      x[j] = x0 + step;
      const Eigen::VectorXd plus = lagrangian_gradient(x);
      x[j] = x0 - step;
      const Eigen::VectorXd minus = lagrangian_gradient(x);
      x[j] = x0;
      const Eigen::VectorXd fd = (plus - minus) / (2 * step);
      for (int r = 0; r < nx; ++r) {
        worst_hess =
            std::max(worst_hess, std::abs(fd(r) - hess(r, j)) / std::max(1.0, std::abs(fd(r))));
      }
    }
    EXPECT_LT(worst_hess, 1e-5) << robot.name;
    std::printf("[ ipopt ] %s (%s): max rel. error gradient %.1e, Jacobian %.1e, Hessian %.1e\n",
                robot.name.c_str(), work_identity ? "work identity" : "node power", worst_grad,
                worst_jac, worst_hess);
  }
}

TEST(IpoptTranscription, DerivativesMatchFiniteDifferences) {
  CheckDerivatives(dynamics::LoadRobot("ur5e"), Ur5eTask(), true);
  CheckDerivatives(dynamics::LoadRobot("ur5e"), Ur5eTask(), false);
  CheckDerivatives(dynamics::LoadRobot("ur5e"), Ur5eTask(), true, 0.6);  // graded nodes
  const dynamics::Robot scara = dynamics::LoadRobot("scara");
  experiments::TaskSampler sampler(scara, 3);
  CheckDerivatives(scara, sampler.Next(), true);
}

// Coulomb friction's curvature in the work-identity objective (the shipped robots' actuators
// may have none).
TEST(IpoptTranscription, CoulombFrictionCurvatureMatchesFiniteDifferences) {
  const dynamics::Robot robot = test::FreeInertiaRobot(
      0.5, R"({"r": 0.2, "coulomb_friction_nm": 0.3, "coulomb_smoothing_rad_s": 0.05})");
  CheckDerivatives(robot, OneJointTask(0.1, 0.9, 1.2), true);
  CheckDerivatives(robot, OneJointTask(0.1, 0.9, 1.2), true, 0.5);
}

// A random C2 cubic spline on the nodes through ToTrajectory and back.
void CheckCubicSplineRoundTrip(double grading) {
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  const Task task = Ur5eTask();
  const int intervals = 12;
  ResidualSplineTrajectory spline(task, 3, intervals, grading);
  std::mt19937 rng(5);
  std::normal_distribution<double> unit(0.0, 0.1);
  Eigen::MatrixXd free(6, spline.num_free());
  for (Eigen::Index k = 0; k < free.size(); ++k) free(k) = unit(rng);
  spline.SetFreeCoefficients(free);
  Transcription nlp(robot.model, task, intervals, true, 1e-5, true, grading);
  const std::vector<double> x = nlp.Sample(spline);
  std::vector<double> g(nlp.num_constraints());
  ASSERT_TRUE(nlp.Constraints(x.data(), g.data()));
  EXPECT_LT(Eigen::Map<const Eigen::VectorXd>(g.data(), g.size()).cwiseAbs().maxCoeff(), 1e-10);
  const auto back = nlp.ToTrajectory(x.data());
  EXPECT_LT((back->FreeCoefficients() - free).cwiseAbs().maxCoeff(), 1e-10);
}

// A C2 cubic spline on the nodes satisfies the integration rows exactly (and the dynamics rows,
// with u = ID sampled), and ToTrajectory gives back the same spline; uniform and graded nodes.
TEST(IpoptTranscription, CubicSplineIsExactAndReturnedAsItIs) {
  for (const double grading : {0.0, 0.5, 0.9}) {
    SCOPED_TRACE(testing::Message() << "grading " << grading);
    CheckCubicSplineRoundTrip(grading);
  }
}

// The graded nodes are the oracle's knot breakpoints: ends shrunk by 1 - a, the middle grown.
TEST(IpoptTranscription, GradedNodesAreTheSplineBreakpoints) {
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  const Task task = Ur5eTask();
  const int intervals = 40;
  Transcription nlp(robot.model, task, intervals, true, 1e-5, true, 0.5);
  const BSplineBasis basis(3, intervals, 0.5);
  double sum = 0.0;
  for (int k = 0; k < intervals; ++k) {
    EXPECT_NEAR(nlp.t(k), task.tf * basis.Breakpoint(k), 1e-14);
    sum += nlp.h(k);
  }
  EXPECT_EQ(nlp.t(0), 0.0);
  EXPECT_EQ(nlp.t(intervals), task.tf);
  EXPECT_NEAR(sum, task.tf, 1e-13);
  const double uniform = task.tf / intervals;
  EXPECT_NEAR(nlp.h(0) / uniform, 0.5, 0.01);
  EXPECT_NEAR(nlp.h(intervals / 2) / uniform, 1.5, 0.01);
  double weights = 0.0;
  for (int k = 0; k <= intervals; ++k) weights += nlp.Weight(k);
  EXPECT_NEAR(weights, task.tf, 1e-13);
}

// ---------------------------------------------------------------------------------------------
// b) Known answers.

// The trapezoid objective is O(h^2) accurate, so the discrete optimum is near, not at, the
// continuous one: the energies must approach the closed form as N grows (by at least 3x per
// halving of h), within `at_100` at the default N = 100; on uniform and on the default graded
// nodes.
template <typename Exact>
void CheckConvergenceOn(const dynamics::Robot& robot, const Task& task, double expected,
                        IpoptOptions::Hessian hessian, double grading, double at_100,
                        Exact&& q_exact, const char* label) {
  std::vector<double> errors;
  for (const int intervals : {50, 100, 200}) {
    IpoptOptions options;
    options.hessian = hessian;
    options.intervals = intervals;
    options.grading = grading;
    const OracleSolution s = IpoptOracle(robot, options).Solve(task);
    ASSERT_EQ(s.status, SolveStatus::kConverged) << s.message;
    ASSERT_TRUE(s.verified);
    EXPECT_TRUE(s.verification.passed);
    double max_q_error = 0.0;
    Eigen::VectorXd q(1), v(1), a(1);
    for (int k = 0; k <= 200; ++k) {
      const double t = task.tf * k / 200;
      s.trajectory->Evaluate(t, q, v, a);
      max_q_error = std::max(max_q_error, std::abs(q(0) - q_exact(t)));
    }
    const double error = std::abs(s.energy.energy_j - expected) / expected;
    errors.push_back(error);
    std::printf(
        "[ ipopt ] %s (%s, grading %.1f), N = %d: %d it, E %.12g J (exact %.12g, rel %.1e), "
        "max|q - q*| %.1e\n",
        label, ToString(hessian), grading, intervals, s.iterations, s.energy.energy_j, expected,
        error, max_q_error);
  }
  EXPECT_LT(errors[1], at_100);
  EXPECT_GT(errors[0], 3 * errors[1]);
  EXPECT_GT(errors[1], 3 * errors[2]);
}

template <typename Exact>
void CheckConvergence(const dynamics::Robot& robot, const Task& task, double expected,
                      IpoptOptions::Hessian hessian, double at_100, Exact&& q_exact,
                      const char* label) {
  for (const double grading : {0.0, IpoptOptions{}.grading}) {
    SCOPED_TRACE(testing::Message() << "grading " << grading);
    CheckConvergenceOn(robot, task, expected, hessian, grading, at_100, q_exact, label);
  }
}

TEST(IpoptOracle, PureInertiaOptimumIsTheCubic) {
  SKIP_WITHOUT_IPOPT();
  const double izz = 0.7, r = 1.5, q0 = -0.3, dq = 1.2, tf = 1.3;
  const dynamics::Robot robot = test::FreeInertiaRobot(izz, R"({"r": 1.5})");
  const Task task = OneJointTask(q0, q0 + dq, tf);
  const double expected = 12.0 * r * izz * izz * dq * dq / (tf * tf * tf);
  auto cubic = [&](double t) {
    const double xi = t / tf;
    return q0 + dq * xi * xi * (3 - 2 * xi);
  };
  for (const auto hessian :
       {IpoptOptions::Hessian::kExact, IpoptOptions::Hessian::kLimitedMemory}) {
    CheckConvergence(robot, task, expected, hessian, 2e-6, cubic, "pure inertia");
  }
  // The prior is the cubic itself, on any grid.
  const OracleSolution s = IpoptOracle(robot).Solve(task);
  EXPECT_NEAR(s.prior_energy.energy_j, expected, 1e-9 * expected);
}

TEST(IpoptOracle, ViscousFrictionOptimumMatchesEulerLagrange) {
  SKIP_WITHOUT_IPOPT();
  // r I^2 q'''' = (r f_v^2 + f_v) q'': q = A + B t + C cosh(l t) + D sinh(l t).
  const double inertia = 1.0, fv = 2.0, r = 1.0, tf = 2.0, q0 = 0.2, dq = 1.0;
  const dynamics::Robot robot =
      test::FreeInertiaRobot(inertia, R"({"r": 1.0, "viscous_friction_nms": 2.0})");
  const Task task = OneJointTask(q0, q0 + dq, tf);
  const double l = std::sqrt((r * fv * fv + fv) / (r * inertia * inertia));
  const double ch = std::cosh(l * tf), sh = std::sinh(l * tf);
  Eigen::Matrix4d m;
  m << 1, 0, 1, 0, 1, tf, ch, sh, 0, 1, 0, l, 0, 1, l * sh, l * ch;
  const Eigen::Vector4d c = m.fullPivLu().solve(Eigen::Vector4d(q0, q0 + dq, 0, 0));
  auto qe = [&](double t) {
    return c(0) + c(1) * t + c(2) * std::cosh(l * t) + c(3) * std::sinh(l * t);
  };
  auto ve = [&](double t) {
    return c(1) + l * (c(2) * std::sinh(l * t) + c(3) * std::cosh(l * t));
  };
  auto ae = [&](double t) { return l * l * (c(2) * std::cosh(l * t) + c(3) * std::sinh(l * t)); };
  std::vector<double> nodes, weights;
  GaussLegendre01(16, &nodes, &weights);
  double exact = 0.0;
  for (int p = 0; p < 200; ++p) {
    for (int k = 0; k < 16; ++k) {
      const double t = (p + nodes[k]) * tf / 200, u = inertia * ae(t) + fv * ve(t);
      exact += tf / 200 * weights[k] * (r * u * u + ve(t) * u);
    }
  }
  CheckConvergence(robot, task, exact, IpoptOptions::Hessian::kExact, 2e-5, qe, "viscous");
  const OracleSolution s = IpoptOracle(robot).Solve(task);
  EXPECT_GT(s.saving(), 0.01);  // the optimum is not the cubic
}

// ---------------------------------------------------------------------------------------------
// c) The Ceres oracle and IPOPT agree on seeded pendulum and SCARA tasks; a warm start from the
// oracle's optimum gives the same answer; the UR5e's hardest tasks agree on the graded nodes.

TEST(IpoptOracle, AgreesWithTheCeresOracle) {
  SKIP_WITHOUT_IPOPT();
  for (const char* name : {"pendulum", "scara"}) {
    const dynamics::Robot robot = dynamics::LoadRobot(name);
    experiments::TaskSampler sampler(robot, 42);
    const MinEnergyOracle oracle(robot);
    const IpoptOracle peer(robot);
    for (int k = 0; k < 3; ++k) {
      const Task task = sampler.Next();
      SCOPED_TRACE(testing::Message() << name << " task " << k);
      const OracleSolution o = oracle.Solve(task);
      const OracleSolution s = peer.Solve(task);
      ASSERT_TRUE(o.converged()) << o.message;
      ASSERT_TRUE(s.converged()) << s.message;
      EXPECT_TRUE(s.verification.passed);
      EXPECT_TRUE(s.limits.checked);
      const double scale = std::max(std::abs(o.energy.energy_j), 1e-3 * o.prior_energy.energy_j);
      EXPECT_LT(std::abs(s.energy.energy_j - o.energy.energy_j), 1e-3 * scale)
          << s.energy.energy_j << " vs " << o.energy.energy_j;
      const OracleSolution w = peer.Solve(task, *o.trajectory);
      ASSERT_TRUE(w.converged()) << w.message;
      EXPECT_NEAR(w.energy.energy_j, s.energy.energy_j, 1e-6 * scale);
      std::printf("[ ipopt ] %s task %d: IPOPT %.9g J (%d it, warm %d it), oracle %.9g J\n", name,
                  k, s.energy.energy_j, s.iterations, w.iterations, o.energy.energy_j);
    }
  }
}

// The two UR5e tasks of the cross-check (experiments/ipopt_crosscheck.cc, seed 42: tasks 2 and
// 11) whose boundary layers a uniform N = 100 grid misses (1.9e-3 and 2.8e-3 above the oracle):
// on the default graded nodes they agree within 0.1 %.
TEST(IpoptOracle, GradedNodesResolveTheUr5eBoundaryLayers) {
  SKIP_WITHOUT_IPOPT();
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  experiments::TaskSampler sampler(robot, 42);
  std::vector<Task> tasks;
  for (int k = 0; k < 12; ++k) tasks.push_back(sampler.Next());
  IpoptOptions uniform;
  uniform.grading = 0.0;
  uniform.verify = false;
  IpoptOptions graded;
  graded.verify = false;
  const MinEnergyOracle oracle(robot);
  for (const int k : {2, 11}) {
    SCOPED_TRACE(testing::Message() << "task " << k);
    const OracleSolution o = oracle.Solve(tasks[k]);
    ASSERT_TRUE(o.converged()) << o.message;
    const double e = o.energy.energy_j;
    const OracleSolution u = IpoptOracle(robot, uniform).Solve(tasks[k]);
    const OracleSolution g = IpoptOracle(robot, graded).Solve(tasks[k]);
    ASSERT_TRUE(u.converged()) << u.message;
    ASSERT_TRUE(g.converged()) << g.message;
    std::printf("[ ipopt ] UR5e task %d: oracle %.9g J, uniform %.9g J, graded %.9g J\n", k, e,
                u.energy.energy_j, g.energy.energy_j);
    EXPECT_GT(std::abs(u.energy.energy_j - e), 1e-3 * std::abs(e));
    EXPECT_LT(std::abs(g.energy.energy_j - e), 1e-3 * std::abs(e));
  }
}

// ---------------------------------------------------------------------------------------------
// d) Statuses tell the truth: effort limits below the pendulum's gravity torque cannot be held.

TEST(IpoptOracle, ImpossibleLimitsAreReportedInfeasible) {
  SKIP_WITHOUT_IPOPT();
  dynamics::Robot robot = dynamics::LoadRobot("pendulum");
  experiments::TaskSampler sampler(robot, 42);
  const Task task = sampler.Next();
  robot.model.limits[0].effort = 1e-3;
  const OracleSolution s = IpoptOracle(robot).Solve(task);
  EXPECT_FALSE(s.converged());
  EXPECT_EQ(s.status, SolveStatus::kInfeasible) << ToString(s.status) << ": " << s.message;
  ASSERT_TRUE(s.limits.checked);
  EXPECT_FALSE(s.limits.feasible);
  // With limits off the same task is an ordinary optimum.
  IpoptOptions off;
  off.limits = false;
  const OracleSolution free = IpoptOracle(robot, off).Solve(task);
  EXPECT_TRUE(free.converged()) << free.message;
  EXPECT_FALSE(free.limits.checked);
}

// ---------------------------------------------------------------------------------------------
// e) Bad input.

template <typename F>
void ExpectInvalidArgument(F&& call, const std::string& needle) {
  test::ExpectErrorMentioning<ecotraj::InvalidArgument>(call, {needle}, "ecotraj::InvalidArgument");
}

TEST(IpoptOracle, RefusesBadTasksAndOptions) {
  SKIP_WITHOUT_IPOPT();
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  const IpoptOracle peer(robot);
  const Task good = Ur5eTask();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto with = [&](auto set) {
    Task t = good;
    set(t);
    return t;
  };
  ExpectInvalidArgument([&] { peer.Solve(with([](Task& t) { t.tf = 0.0; })); }, "tf");
  ExpectInvalidArgument([&] { peer.Solve(with([](Task& t) { t.tf = -1.0; })); }, "tf");
  ExpectInvalidArgument([&] { peer.Solve(with([&](Task& t) { t.tf = nan; })); }, "tf");
  ExpectInvalidArgument([&] { peer.Solve(with([&](Task& t) { t.q0(1) = nan; })); },
                        "is not finite");
  ExpectInvalidArgument([&] { peer.Solve(with([](Task& t) { t.q0 = Eigen::VectorXd::Zero(5); })); },
                        "q0 has 5 entries, the ur5e has 6 joints");
  ExpectInvalidArgument([&] { peer.Solve(with([](Task& t) { t.qf(2) = 3.5; })); },
                        "above the upper limit");
  Task other_tf = good;
  other_tf.tf = 3.0;
  const ResidualSplineTrajectory other_warm(other_tf, 5, 12);
  ExpectInvalidArgument([&] { peer.Solve(good, other_warm); }, "warm start");
  const ResidualSplineTrajectory small_warm(OneJointTask(0, 1, good.tf), 5, 12);
  ExpectInvalidArgument([&] { peer.Solve(good, small_warm); }, "warm start");

  auto bad_options = [&](auto set, const std::string& needle) {
    IpoptOptions o;
    set(o);
    ExpectInvalidArgument([&] { IpoptOracle(robot, o); }, needle);
  };
  bad_options([](IpoptOptions& o) { o.intervals = 1; }, "intervals");
  bad_options([](IpoptOptions& o) { o.intervals = IpoptOptions::kMaxIntervals + 1; }, "intervals");
  bad_options([&](IpoptOptions& o) { o.tolerance = nan; }, "tolerance");
  bad_options([](IpoptOptions& o) { o.max_iterations = -1; }, "max_iterations");
  bad_options([](IpoptOptions& o) { o.max_solver_time_s = 0.0; }, "max_solver_time_s");
  bad_options([](IpoptOptions& o) { o.hessian_step = 0.0; }, "hessian_step");
  bad_options([](IpoptOptions& o) { o.grading = 1.0; }, "grading must be in [0, 1)");
  bad_options([](IpoptOptions& o) { o.grading = -0.1; }, "grading must be in [0, 1)");
  bad_options([&](IpoptOptions& o) { o.grading = nan; }, "grading must be in [0, 1)");
  bad_options([](IpoptOptions& o) { o.warm_start_mu_init = 0.0; }, "warm_start_mu_init");
}

TEST(IpoptOracle, IterationBudgetIsNoConvergence) {
  SKIP_WITHOUT_IPOPT();
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  IpoptOptions options;
  options.max_iterations = 1;
  const OracleSolution s = IpoptOracle(robot, options).Solve(Ur5eTask());
  EXPECT_EQ(s.status, SolveStatus::kNoConvergence) << s.message;
  EXPECT_NE(s.message.find("Maximum_Iterations_Exceeded"), std::string::npos) << s.message;
}

TEST(IpoptOracle, WithoutIpoptTheConstructorRefuses) {
  if (IpoptAvailable()) GTEST_SKIP() << "built with IPOPT " << IpoptVersion();
  const dynamics::Robot robot = dynamics::LoadRobot("pendulum");
  test::ExpectErrorMentioning<ecotraj::Error>([&] { IpoptOracle peer(robot); },
                                              {"built without IPOPT"}, "ecotraj::Error");
}

}  // namespace
}  // namespace ecotraj::ocp
