// The oracle's per-node cost: residuals equal an independent evaluation (spline trajectory +
// RNEA), analytic Jacobians agree with ceres::GradientChecker for every shipped robot (the UR5e
// with Coulomb friction, with sigma = +-1 and sigma = 0 joints), and the Coulomb residual pair has
// the documented square and derivative.
#include "ecotraj/ocp/collocation_cost.h"

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/bspline.h"
#include "ecotraj/ocp/residual_spline.h"

namespace ecotraj::ocp {
namespace {

/// Slots of a node as min_energy_problem.cc builds them: free column j = node.first + k - 2.
std::vector<int> SlotsOf(const CollocationNode& node, int degree, int num_free) {
  std::vector<int> slots;
  for (int k = 0; k <= degree; ++k) {
    const int j = node.first + k - 2;
    if (j >= 0 && j < num_free) slots.push_back(k);
  }
  return slots;
}

/// A random task within the joint limits (clipped to +-pi around `centre`, radius `radius`).
Task RandomTask(const dynamics::Model& model, const Eigen::VectorXd& centre, double radius,
                double tf_lo, double tf_hi, std::mt19937& rng) {
  const int n = model.nv();
  Task task;
  task.q0.resize(n);
  task.qf.resize(n);
  for (int i = 0; i < n; ++i) {
    const double lo = std::max(model.limits[i].lower, centre(i) - radius);
    const double hi = std::min(model.limits[i].upper, centre(i) + radius);
    task.q0(i) = std::uniform_real_distribution<double>(lo, hi)(rng);
    task.qf(i) = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  task.tf = std::uniform_real_distribution<double>(tf_lo, tf_hi)(rng);
  return task;
}

struct RobotCase {
  const char* name;
  Eigen::VectorXd centre;
  double radius;
  double tf_lo, tf_hi;
};

std::vector<RobotCase> Cases() {
  Eigen::VectorXd ur5e_home(6);
  ur5e_home << 0.0, -1.57, 1.57, -1.57, -1.57, 0.0;
  return {{"pendulum", Eigen::VectorXd::Zero(1), M_PI / 4, 1.0, 1.5},
          {"scara", Eigen::Vector2d(M_PI / 2, 3 * M_PI / 8), M_PI / 2, 2.5, 3.5},
          {"ur5e", ur5e_home, 1.0, 2.5, 3.0}};
}

/// CoulombResidualPair as the header documents it, computed independently:
///     sigma != 0:  r_0 = sqrt(eps) sqrt(f - sigma x + kappa - gamma^2 tanh^2 x),
///                  r_1 = sqrt(eps) gamma tanh x,   f = x tanh x, x = v / eps;
///     sigma == 0:  r_0 = sign(v) sqrt(v tanh(v / eps)), r_1 = 0.
void ExpectedCoulombPair(double v, double eps, double sigma, double out[2]) {
  const double x = v / eps, th = std::tanh(x);
  if (sigma == 0.0) {
    out[0] = std::copysign(std::sqrt(v * th), v);
    out[1] = 0.0;
    return;
  }
  const double g2 = kCoulombCurvature * kCoulombCurvature;
  out[0] = std::sqrt(eps) * std::sqrt(x * th - sigma * x + kCoulombPairShift - g2 * th * th);
  out[1] = std::sqrt(eps) * kCoulombCurvature * th;
}

/// GradientChecker differentiates with Ridders' method from an initial step of
/// ridders_relative_initial_step_size |c| (default 1e-2). With Coulomb friction the residuals vary
/// on the scale of the smoothing width eps (0.05 rad/s on the UR5e), i.e. over coefficient changes
/// of ~eps tf / |N'| ~ 1e-3, so from the default step the extrapolation returns O(1)-wrong
/// derivatives (seen: 0.594 for an exact 0.567). Robots with Coulomb friction get 1e-5 (1e-4 still
/// leaves 1.6e-5 errors; 3e-5 and 1e-5 agree to 1e-9).
ceres::NumericDiffOptions DiffOptionsFor(const dynamics::Model& model) {
  ceres::NumericDiffOptions options;
  for (const dynamics::Actuator& act : model.actuators) {
    if (act.coulomb_friction > 0) options.ridders_relative_initial_step_size = 1e-5;
  }
  return options;
}

struct ProbeStats {
  int probes = 0;
  int raw_flagged = 0;                    ///< probes GradientChecker's entrywise test rejected
  double worst_relative_error = 0.0;      ///< row-scaled
  double worst_raw_relative_error = 0.0;  ///< GradientChecker's entrywise relative error
  double worst_own_fd_error = 0.0;        ///< row-scaled, against our own central difference
  void Add(const ProbeStats& o) {
    probes += o.probes;
    raw_flagged += o.raw_flagged;
    worst_relative_error = std::max(worst_relative_error, o.worst_relative_error);
    worst_raw_relative_error = std::max(worst_raw_relative_error, o.worst_raw_relative_error);
    worst_own_fd_error = std::max(worst_own_fd_error, o.worst_own_fd_error);
  }
};

/// Probes every node of the grid of `basis` with the free coefficients `free` (n x num_free):
/// Jacobians by GradientChecker, and residuals against an independent evaluation of the spline
/// trajectory and RNEA. Returns statistics; failures are reported with `trace`.
ProbeStats ProbeAllNodes(const dynamics::Model& model, const Task& task, int degree, int segments,
                         int points, Eigen::MatrixXd free, const std::string& trace,
                         const ceres::NumericDiffOptions& diff_options) {
  ProbeStats stats;
  const int n = model.nv();
  ResidualSplineTrajectory trajectory(task, degree, segments);
  const int num_free = trajectory.num_free();
  EXPECT_EQ(free.rows(), n);
  EXPECT_EQ(free.cols(), num_free);
  trajectory.SetFreeCoefficients(free);
  const CollocationGrid grid(trajectory.basis(), points);
  EXPECT_EQ(static_cast<int>(grid.nodes().size()), segments * points);
  dynamics::Data data(model);
  Eigen::VectorXd q(n), v(n), a(n);
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  for (const CollocationNode& node : grid.nodes()) {
    const std::vector<int> slots = SlotsOf(node, degree, num_free);
    if (slots.empty()) continue;
    std::vector<double*> blocks;
    for (int k : slots) blocks.push_back(free.col(node.first + k - 2).data());
    const CollocationCost cost(model, task, node, slots);

    // Residual layout and values (independent path: trajectory + RNEA + friction).
    trajectory.Evaluate(node.xi * task.tf, q, v, a);
    const Eigen::VectorXd u = dynamics::Rnea(model, data, q, v, a);
    std::vector<double> expected;
    const double w = node.weight * task.tf;
    for (int i = 0; i < n; ++i) expected.push_back(std::sqrt(w * model.actuators[i].r) * u(i));
    for (int i = 0; i < n; ++i) {
      if (model.actuators[i].viscous_friction > 0) {
        expected.push_back(std::sqrt(w * model.actuators[i].viscous_friction) * v(i));
      }
    }
    for (int i = 0; i < n; ++i) {
      const dynamics::Actuator& act = model.actuators[i];
      if (act.coulomb_friction > 0) {  // two rows, written out from the header's formulas
        const double dq = task.qf(i) - task.q0(i);
        const double sigma = dq > 0 ? 1.0 : (dq < 0 ? -1.0 : 0.0);
        double pair[2];
        ExpectedCoulombPair(v(i), act.coulomb_smoothing, sigma, pair);
        expected.push_back(std::sqrt(w * act.coulomb_friction) * pair[0]);
        expected.push_back(std::sqrt(w * act.coulomb_friction) * pair[1]);
      }
    }
    EXPECT_EQ(cost.num_residuals(), static_cast<int>(expected.size())) << trace;
    EXPECT_EQ(cost.parameter_block_sizes().size(), slots.size()) << trace;
    std::vector<double> residuals(cost.num_residuals());
    EXPECT_TRUE(cost.Evaluate(blocks.data(), residuals.data(), nullptr)) << trace;
    double scale = 1.0;
    for (double e : expected) scale = std::max(scale, std::abs(e));
    for (size_t r = 0; r < residuals.size() && r < expected.size(); ++r) {
      EXPECT_NEAR(residuals[r], expected[r], 1e-11 * scale)
          << trace << " xi " << node.xi << " residual row " << r;
    }

    // The analytic Jacobian, evaluated directly.
    const int rows = cost.num_residuals();
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jac(
        slots.size(),
        Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>(rows, n));
    std::vector<double*> jac_ptrs;
    for (auto& j : jac) jac_ptrs.push_back(j.data());
    std::vector<double> r0(rows), rp(rows), rm(rows);
    EXPECT_TRUE(cost.Evaluate(blocks.data(), r0.data(), jac_ptrs.data())) << trace;
    for (int r = 0; r < rows; ++r) {  // Rnea and ComputeRneaDerivatives agree
      EXPECT_NEAR(r0[r], residuals[r], 1e-13 * scale)
          << trace << " residual " << r << " differs with Jacobians";
    }
    // Error measure: |J - J_fd| relative to the largest entry of the residual row (over all
    // blocks), floored at 1e-2 of the node Jacobian's largest entry. GradientChecker's own verdict
    // is purely relative per entry, so it rejects entries of ~1e-13 (far basis tails, a Coulomb
    // row deep in saturation) whose finite difference is off by ~1e-18; its verdicts are only
    // counted.
    Eigen::VectorXd row_scale = Eigen::VectorXd::Zero(rows);
    for (const auto& j : jac) row_scale = row_scale.cwiseMax(j.cwiseAbs().rowwise().maxCoeff());
    const double jac_scale = row_scale.maxCoeff();
    row_scale = row_scale.cwiseMax(1e-2 * jac_scale);
    EXPECT_GT(jac_scale, 0.0) << trace;

    const ceres::GradientChecker checker(&cost, no_manifolds, diff_options);
    ceres::GradientChecker::ProbeResults results;
    const bool raw_ok = checker.Probe(blocks.data(), 1e-6, &results);
    EXPECT_TRUE(results.return_value) << trace;
    EXPECT_EQ(results.jacobians.size(), slots.size()) << trace;
    EXPECT_EQ(results.numeric_jacobians.size(), slots.size()) << trace;
    if (results.jacobians.size() != slots.size() ||
        results.numeric_jacobians.size() != slots.size()) {
      continue;
    }
    double worst = 0;
    for (size_t b = 0; b < slots.size(); ++b) {
      const Eigen::MatrixXd& ja = results.jacobians[b];
      const Eigen::MatrixXd& jn = results.numeric_jacobians[b];
      EXPECT_EQ((ja - jac[b]).cwiseAbs().maxCoeff(), 0.0) << trace;
      for (int r = 0; r < ja.rows(); ++r) {
        for (int col = 0; col < ja.cols(); ++col) {
          const double err = std::abs(ja(r, col) - jn(r, col)) / row_scale(r);
          worst = std::max(worst, err);
          EXPECT_LE(err, 1e-6) << trace << " xi " << node.xi << " first " << node.first << " block "
                               << b << " (slot " << slots[b] << ") row " << r << " col " << col
                               << ": analytic " << ja(r, col) << " GradientChecker " << jn(r, col)
                               << " row scale " << row_scale(r);
        }
      }
    }
    // An independent central difference (absolute step 1e-7 on every coefficient).
    const double h = 1e-7;
    for (size_t b = 0; b < slots.size(); ++b) {
      for (int col = 0; col < n; ++col) {
        const double saved = blocks[b][col];
        blocks[b][col] = saved + h;
        cost.Evaluate(blocks.data(), rp.data(), nullptr);
        blocks[b][col] = saved - h;
        cost.Evaluate(blocks.data(), rm.data(), nullptr);
        blocks[b][col] = saved;
        for (int r = 0; r < rows; ++r) {
          const double fd = (rp[r] - rm[r]) / (2 * h);
          const double err = std::abs(jac[b](r, col) - fd) / row_scale(r);
          stats.worst_own_fd_error = std::max(stats.worst_own_fd_error, err);
          EXPECT_LE(err, 1e-6) << trace << " xi " << node.xi << " own central difference, block "
                               << b << " row " << r << " col " << col << ": analytic "
                               << jac[b](r, col) << " numeric " << fd;
        }
      }
    }
    ++stats.probes;
    if (!raw_ok) ++stats.raw_flagged;
    stats.worst_relative_error = std::max(stats.worst_relative_error, worst);
    stats.worst_raw_relative_error =
        std::max(stats.worst_raw_relative_error, results.maximum_relative_error);
  }
  return stats;
}

TEST(CollocationCost, JacobianMatchesFiniteDifferencesOnShippedRobots) {
  const unsigned seed = 4242;
  std::mt19937 rng(seed);
  for (const RobotCase& c : Cases()) {
    const dynamics::Robot robot = dynamics::LoadRobot(c.name);
    const int n = robot.model.nv();
    ProbeStats total;
    for (const auto& [degree, segments] :
         std::vector<std::pair<int, int>>{{5, 12}, {3, 6}, {7, 4}}) {
      for (int trial = 0; trial < 2; ++trial) {
        const Task task = RandomTask(robot.model, c.centre, c.radius, c.tf_lo, c.tf_hi, rng);
        const int num_free = segments + degree - 4;
        Eigen::MatrixXd free(n, num_free);
        for (int i = 0; i < free.size(); ++i) {
          free(i) = std::normal_distribution<double>(0.0, 0.1)(rng);
        }
        const std::string trace = std::string(c.name) + " seed " + std::to_string(seed) +
                                  " degree " + std::to_string(degree) + " segments " +
                                  std::to_string(segments) + " trial " + std::to_string(trial);
        total.Add(ProbeAllNodes(robot.model, task, degree, segments, degree + 1, free, trace,
                                DiffOptionsFor(robot.model)));
      }
    }
    std::printf(
        "[ collocation ] %-8s %d nodes probed, worst row-scaled Jacobian error %.2e (entrywise "
        "%.2e, GradientChecker rejected %d; own central difference %.2e)\n",
        c.name, total.probes, total.worst_relative_error, total.worst_raw_relative_error,
        total.raw_flagged, total.worst_own_fd_error);
  }
}

TEST(StackedCost, StacksItsPartsRowsAndMatchesFiniteDifferences) {
  // The Gauss nodes of each interval stacked into one cost (the oracle's residual blocks): its
  // residuals and Jacobians are its parts' in order (the compressed parts' remainders folded
  // into one last row: the same sum of squares), also when Ceres asks for some blocks only;
  // and, in the full (differentiable) layout, its Jacobian is the central difference of its
  // residuals.
  std::mt19937 rng(515);
  for (const RobotCase& c : Cases()) {
    const dynamics::Robot robot = dynamics::LoadRobot(c.name);
    const dynamics::Model& model = robot.model;
    const int n = model.nv(), degree = 5, segments = 6, points = 4;
    const Task task = RandomTask(model, c.centre, c.radius, c.tf_lo, c.tf_hi, rng);
    const BSplineBasis basis(degree, segments);
    const int num_free = basis.num_basis() - 4;
    Eigen::MatrixXd free(n, num_free);
    for (int i = 0; i < free.size(); ++i) free(i) = std::normal_distribution<double>(0, 0.1)(rng);
    const CollocationGrid grid(basis, points);
    for (bool compressed : {true, false}) {
      for (int s = 0; s < segments; ++s) {
        SCOPED_TRACE(testing::Message()
                     << c.name << " interval " << s << " compressed " << compressed);
        std::vector<std::unique_ptr<CollocationCost>> parts;
        std::vector<const CollocationCost*> alone;
        const std::vector<int> slots = SlotsOf(grid.nodes()[s * points], degree, num_free);
        ASSERT_FALSE(slots.empty());
        for (int g = 0; g < points; ++g) {
          const CollocationNode& node = grid.nodes()[s * points + g];
          ASSERT_EQ(SlotsOf(node, degree, num_free), slots);  // one support per interval
          parts.push_back(std::make_unique<CollocationCost>(
              model, task, node, slots, std::vector<LimitHinge>{}, nullptr, true, compressed));
          alone.push_back(
              new CollocationCost(model, task, node, slots, {}, nullptr, true, compressed));
        }
        const StackedCost stacked(std::move(parts));
        ASSERT_EQ(stacked.parameter_block_sizes().size(), slots.size());
        const int first = grid.nodes()[s * points].first;
        std::vector<double*> blocks;
        for (int k : slots) blocks.push_back(free.col(first + k - 2).data());
        const int rows = stacked.num_residuals();
        using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
        std::vector<RowMajor> jac(slots.size(), RowMajor::Constant(rows, n, 7.0));
        std::vector<double*> jac_ptrs;
        for (auto& j : jac) jac_ptrs.push_back(j.data());
        jac_ptrs[1] = nullptr;  // a block held constant: not written
        std::vector<double> r(rows);
        ASSERT_TRUE(stacked.Evaluate(blocks.data(), r.data(), jac_ptrs.data()));
        EXPECT_TRUE((jac[1].array() == 7.0).all());
        // Without Jacobians (the nodes' torques in one batch): the same rows to rounding.
        std::vector<double> r_alone(rows, 7.0);
        ASSERT_TRUE(stacked.Evaluate(blocks.data(), r_alone.data(), nullptr));
        for (int k = 0; k < rows; ++k) {
          EXPECT_NEAR(r_alone[k], r[k], 1e-12 * std::max(1.0, std::abs(r[k]))) << "row " << k;
        }
        // The compressed layout's remainder rows (the last row of each part, zero Jacobian)
        // are folded into the stacked cost's last row.
        const bool folded =
            compressed && std::any_of(model.actuators.begin(), model.actuators.end(),
                                      [](const dynamics::Actuator& act) {
                                        return act.viscous_friction > 0.0 ||
                                               act.coulomb_friction > 0.0;
                                      });
        int row = 0;
        double remainder2 = 0.0, alone_sum2 = 0.0, stacked_sum2 = 0.0;
        for (const CollocationCost* part : alone) {
          const int m = part->num_residuals(), kept = folded ? m - 1 : m;
          std::vector<RowMajor> pj(slots.size(), RowMajor(m, n));
          std::vector<double*> pj_ptrs;
          for (auto& j : pj) pj_ptrs.push_back(j.data());
          std::vector<double> pr(m);
          ASSERT_TRUE(part->Evaluate(blocks.data(), pr.data(), pj_ptrs.data()));
          for (int k = 0; k < kept; ++k) EXPECT_EQ(r[row + k], pr[k]) << "row " << row + k;
          for (int k = 0; k < m; ++k) alone_sum2 += pr[k] * pr[k];
          if (folded) {
            remainder2 += pr[m - 1] * pr[m - 1];
            for (const auto& j : pj) EXPECT_EQ(j.row(m - 1).cwiseAbs().maxCoeff(), 0.0);
          }
          for (size_t b = 0; b < slots.size(); ++b) {
            if (b == 1) continue;
            EXPECT_EQ((jac[b].middleRows(row, kept) - pj[b].topRows(kept)).cwiseAbs().maxCoeff(),
                      0.0)
                << "block " << b << " rows from " << row;
          }
          row += kept;
          delete part;
        }
        if (folded) {
          EXPECT_NEAR(r[row], std::sqrt(remainder2), 1e-14 * std::max(1.0, r[row]));
          for (size_t b = 0; b < slots.size(); ++b) {
            if (b == 1) continue;
            EXPECT_EQ(jac[b].row(row).cwiseAbs().maxCoeff(), 0.0);
          }
          ++row;
        }
        EXPECT_EQ(row, rows);
        for (double x : r) stacked_sum2 += x * x;
        EXPECT_NEAR(stacked_sum2, alone_sum2, 1e-12 * std::max(1.0, alone_sum2));
        if (compressed) continue;  // its rows are a square root of a model, not derivatives
        // Central differences of the stacked residuals, row-scaled as ProbeAllNodes does.
        jac_ptrs[1] = jac[1].data();
        ASSERT_TRUE(stacked.Evaluate(blocks.data(), r.data(), jac_ptrs.data()));
        Eigen::VectorXd row_scale = Eigen::VectorXd::Zero(rows);
        for (const auto& j : jac) row_scale = row_scale.cwiseMax(j.cwiseAbs().rowwise().maxCoeff());
        row_scale = row_scale.cwiseMax(1e-2 * row_scale.maxCoeff());
        std::vector<double> rp(rows), rm(rows);
        const double h = 1e-7;
        for (size_t b = 0; b < slots.size(); ++b) {
          for (int col = 0; col < n; ++col) {
            const double saved = blocks[b][col];
            blocks[b][col] = saved + h;
            ASSERT_TRUE(stacked.Evaluate(blocks.data(), rp.data(), nullptr));
            blocks[b][col] = saved - h;
            ASSERT_TRUE(stacked.Evaluate(blocks.data(), rm.data(), nullptr));
            blocks[b][col] = saved;
            for (int k = 0; k < rows; ++k) {
              const double fd = (rp[k] - rm[k]) / (2 * h);
              EXPECT_LE(std::abs(jac[b](k, col) - fd) / row_scale(k), 1e-6)
                  << "block " << b << " row " << k << " col " << col;
            }
          }
        }
      }
    }
  }
}

TEST(CollocationCost, CoulombBothSigmaCasesOnUr5e) {
  // The UR5e has Coulomb friction on every joint. Joints 1 and 4 do not move (qf_i == q0_i,
  // sigma = 0); the others move in both directions (sigma = +-1). Three coefficient sets: random,
  // zero (so v_i = 0 exactly at every node of the still joints: the small-|v| branch) and tiny.
  const unsigned seed = 99;
  std::mt19937 rng(seed);
  const dynamics::Robot robot = dynamics::LoadRobot("ur5e");
  const dynamics::Model& model = robot.model;
  for (int i = 0; i < 6; ++i) ASSERT_GT(model.actuators[i].coulomb_friction, 0.0) << i;
  Task task;
  task.q0.resize(6);
  task.q0 << 0.1, -1.5, 1.4, -1.6, -1.5, 0.2;
  task.qf = task.q0;
  task.qf(0) += 0.8;
  task.qf(2) -= 0.6;
  task.qf(3) += 0.4;
  task.qf(5) -= 0.9;
  task.tf = 2.7;
  const int degree = 5, segments = 12, num_free = segments + degree - 4;
  ProbeStats total;
  for (const double sd : {0.1, 0.0, 1e-4}) {
    Eigen::MatrixXd free(6, num_free);
    for (int i = 0; i < free.size(); ++i) free(i) = sd * std::normal_distribution<double>()(rng);
    const std::string trace =
        "ur5e sigma mix, seed " + std::to_string(seed) + " coefficient sd " + std::to_string(sd);
    total.Add(ProbeAllNodes(model, task, degree, segments, degree + 1, free, trace,
                            DiffOptionsFor(model)));
  }
  std::printf(
      "[ collocation ] ur5e sigma in {-1, 0, +1}: %d nodes probed, worst row-scaled %.2e "
      "(entrywise %.2e, GradientChecker rejected %d; own central difference %.2e)\n",
      total.probes, total.worst_relative_error, total.worst_raw_relative_error, total.raw_flagged,
      total.worst_own_fd_error);
}

// A budget-limited Levenberg-Marquardt solve of the oracle's unconstrained problem (one
// compressed cost per Gauss node, every robot, seeded random tasks and starts) ends at the
// same point, cost, iteration count and termination with the costs skipping its last Jacobian
// (FinalJacobianSkip) as without: the skip fires exactly once per solve that used its whole
// budget with an accepted last step, never in a solve that converged earlier.
TEST(FinalJacobianSkip, ABudgetLimitedSolveEndsWhereItWouldWithoutIt) {
  std::mt19937 rng(919);
  int fired = 0, converged = 0;
  for (const RobotCase& c : Cases()) {
    const dynamics::Robot robot = dynamics::LoadRobot(c.name);
    const dynamics::Model& model = robot.model;
    const int n = model.nv(), degree = 5, segments = 6;
    const BSplineBasis basis(degree, segments);
    const int num_free = basis.num_basis() - 4;
    const CollocationGrid grid(basis, 4);
    for (int trial = 0; trial < 4; ++trial) {
      const Task task = RandomTask(model, c.centre, c.radius, c.tf_lo, c.tf_hi, rng);
      Eigen::MatrixXd start(n, num_free);
      for (int i = 0; i < start.size(); ++i) {
        start(i) = std::normal_distribution<double>(0, 0.05)(rng);
      }
      for (int budget : {1, 2, 3, 100}) {
        SCOPED_TRACE(testing::Message() << c.name << " trial " << trial << " budget " << budget);
        Eigen::MatrixXd x[2];
        ceres::Solver::Summary summary[2];
        FinalJacobianSkip skip[2];
        for (int with : {0, 1}) {
          ceres::Problem::Options po;
          po.evaluation_callback = &skip[with];
          ceres::Problem problem(po);
          x[with] = start;
          for (const CollocationNode& node : grid.nodes()) {
            const std::vector<int> slots = SlotsOf(node, degree, num_free);
            auto* cost = new CollocationCost(model, task, node, slots, {}, nullptr, true,
                                             /*compressed=*/true);
            if (with) cost->SetFinalJacobianSkip(&skip[with]);
            std::vector<double*> blocks;
            for (int k : slots) blocks.push_back(x[with].col(node.first + k - 2).data());
            problem.AddResidualBlock(cost, nullptr, blocks);
          }
          ceres::Solver::Options so;
          so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
          so.max_num_iterations = budget;
          so.function_tolerance = 1e-10;
          so.gradient_tolerance = 1e-12;
          so.parameter_tolerance = 1e-10;
          so.logging_type = ceres::SILENT;
          skip[with].Reset(budget);
          ceres::Solve(so, &problem, &summary[with]);
        }
        EXPECT_EQ(x[1], x[0]);
        // The cost there from the residuals alone (RNEA, not its derivatives' pass): the same up
        // to rounding.
        EXPECT_NEAR(summary[1].final_cost, summary[0].final_cost, 1e-13 * summary[0].final_cost);
        EXPECT_EQ(summary[1].termination_type, summary[0].termination_type);
        EXPECT_EQ(summary[1].iterations.size(), summary[0].iterations.size());
        EXPECT_EQ(summary[1].num_successful_steps, summary[0].num_successful_steps);
        // The callbacks saw the same evaluations; skip() was raised the same way in both.
        EXPECT_EQ(skip[1].skipped(), skip[0].skipped());
        const bool budget_used = summary[0].termination_type == ceres::NO_CONVERGENCE;
        const bool last_accepted = summary[0].iterations.back().step_is_successful;
        EXPECT_EQ(skip[1].skipped(), budget_used && last_accepted ? 1 : 0);
        fired += skip[1].skipped();
        converged += summary[0].termination_type == ceres::CONVERGENCE;
      }
    }
  }
  EXPECT_GT(fired, 10);
  EXPECT_GT(converged, 0);
}

TEST(CollocationCost, GridHasTheGaussNodesOfEveryInterval) {
  const BSplineBasis basis(5, 7);
  const CollocationGrid grid(basis, 6);
  ASSERT_EQ(grid.nodes().size(), 42u);
  std::vector<double> gx, gw;
  GaussLegendre01(6, &gx, &gw);
  double sum_w = 0;
  for (size_t k = 0; k < grid.nodes().size(); ++k) {
    const CollocationNode& node = grid.nodes()[k];
    const int s = static_cast<int>(k) / 6, g = static_cast<int>(k) % 6;
    EXPECT_NEAR(node.xi, (s + gx[g]) / 7.0, 1e-15);
    EXPECT_NEAR(node.weight, gw[g] / 7.0, 1e-15);
    double v[8], d1[8], d2[8];
    EXPECT_EQ(node.first, basis.Evaluate(node.xi, v, d1, d2));
    for (int r = 0; r <= 5; ++r) {
      EXPECT_EQ(node.n0[r], v[r]);
      EXPECT_EQ(node.n1[r], d1[r]);
      EXPECT_EQ(node.n2[r], d2[r]);
    }
    sum_w += node.weight;
  }
  EXPECT_NEAR(sum_w, 1.0, 1e-14);
}

TEST(CoulombResidualPair, SquaresDerivativesAndPositivity) {
  // r_0^2 + r_1^2 = v tanh(v / eps) - sigma v + kappa eps (sigma != 0) or v tanh(v / eps)
  // (sigma == 0); r_0 >= 0 with r_0^2 >= (kappa - 0.82) eps (sigma != 0; the minimum of
  // x tanh x - x - 0.8 tanh^2 x is -0.8155); derivatives match central
  // differences over v in [-20 eps, 20 eps].
  ASSERT_EQ(kCoulombPairShift, 3.0);
  ASSERT_NEAR(kCoulombCurvature * kCoulombCurvature, 0.8, 1e-15);
  int checked = 0;
  double worst_derivative_error = 0.0, min_r0_squared_over_eps = 1e300;
  for (const double eps : {0.05, 0.01, 1.0, 3e-4}) {
    for (const double sigma : {1.0, -1.0, 0.0}) {
      const int samples = 4001;
      for (int s = 0; s < samples; ++s) {
        const double v = -20 * eps + 40 * eps * s / (samples - 1);
        SCOPED_TRACE(testing::Message() << "eps " << eps << " sigma " << sigma << " v " << v);
        double r[2] = {NAN, NAN}, d[2] = {NAN, NAN};
        CoulombResidualPair(v, eps, sigma, r, d);
        ASSERT_TRUE(std::isfinite(r[0]) && std::isfinite(r[1]));
        ASSERT_TRUE(std::isfinite(d[0]) && std::isfinite(d[1]));
        double expected[2];
        ExpectedCoulombPair(v, eps, sigma, expected);
        EXPECT_NEAR(r[0], expected[0], 1e-14 * (std::abs(expected[0]) + std::sqrt(eps)));
        EXPECT_NEAR(r[1], expected[1], 1e-14 * (std::abs(expected[1]) + std::sqrt(eps)));
        const double f = v * std::tanh(v / eps);
        const double sum_sq = r[0] * r[0] + r[1] * r[1];
        if (sigma != 0.0) {
          EXPECT_GE(r[0], 0.0);
          EXPECT_GE(r[0] * r[0], (kCoulombPairShift - 0.82) * eps);
          min_r0_squared_over_eps = std::min(min_r0_squared_over_eps, r[0] * r[0] / eps);
          const double target = f - sigma * v + kCoulombPairShift * eps;
          EXPECT_NEAR(sum_sq, target, 1e-13 * (std::abs(target) + eps));
        } else {
          EXPECT_NEAR(sum_sq, f, 1e-13 * (f + 1e-8 * eps));
          EXPECT_EQ(r[1], 0.0);
          EXPECT_EQ(d[1], 0.0);
          if (v != 0) {
            EXPECT_EQ(std::signbit(r[0]), std::signbit(v));  // sign(v) sqrt(f)
          }
          double droot = 0;
          EXPECT_EQ(SignedCoulombRoot(v, eps, &droot), r[0]);
          EXPECT_EQ(droot, d[0]);
        }
        // Central differences with h = 1e-6 eps; the residuals are smooth on the scale eps.
        const double h = 1e-6 * eps;
        double rp[2], rm[2], dp[2], dm[2];
        CoulombResidualPair(v + h, eps, sigma, rp, dp);
        CoulombResidualPair(v - h, eps, sigma, rm, dm);
        const double scale = 1.0 / std::sqrt(eps);  // |r'| ~ 1 / sqrt(eps)
        for (int k = 0; k < 2; ++k) {
          const double fd = (rp[k] - rm[k]) / (2 * h);
          EXPECT_NEAR(d[k], fd, 1e-5 * scale) << "row " << k;
          worst_derivative_error = std::max(worst_derivative_error, std::abs(d[k] - fd) / scale);
        }
        ++checked;
      }
    }
  }
  std::printf(
      "[ coulomb ] %d points, worst derivative error %.2e / (1/sqrt(eps)), min r0^2 / eps %.4f\n",
      checked, worst_derivative_error, min_r0_squared_over_eps);
}

TEST(CoulombResidualPair, KnownValues) {
  const double eps = 0.05, kappa = kCoulombPairShift, gamma = kCoulombCurvature;
  double r[2], d[2];
  // sigma = 0 at v = 0: r_0 = 0, r_0' = 1 / sqrt(eps) (r_0 ~ v / sqrt(eps) near 0).
  CoulombResidualPair(0.0, eps, 0.0, r, d);
  EXPECT_EQ(r[0], 0.0);
  EXPECT_NEAR(d[0], 1.0 / std::sqrt(eps), 1e-12);
  // sigma = +-1 at v = 0: r_0 = sqrt(kappa eps), r_0' = -sigma / (2 sqrt(kappa eps)), r_1 = 0,
  // r_1' = gamma / sqrt(eps).
  for (const double sigma : {1.0, -1.0}) {
    CoulombResidualPair(0.0, eps, sigma, r, d);
    EXPECT_NEAR(r[0], std::sqrt(kappa * eps), 1e-15);
    EXPECT_NEAR(d[0], -sigma / (2 * std::sqrt(kappa * eps)), 1e-12);
    EXPECT_EQ(r[1], 0.0);
    EXPECT_NEAR(d[1], gamma / std::sqrt(eps), 1e-12);
  }
  // Far in the task's direction f - sigma v -> 0: r_0^2 -> (kappa - gamma^2) eps, r_1 -> sqrt(eps)
  // gamma, both flat.
  CoulombResidualPair(50 * eps, eps, 1.0, r, d);
  EXPECT_NEAR(r[0], std::sqrt((kappa - gamma * gamma) * eps), 1e-12);
  EXPECT_NEAR(r[1], std::sqrt(eps) * gamma, 1e-12);
  EXPECT_NEAR(d[0], 0.0, 1e-12);
  EXPECT_NEAR(d[1], 0.0, 1e-12);
  // Far against it: r_0^2 ~ 2 |v| + (kappa - gamma^2) eps.
  CoulombResidualPair(-50 * eps, eps, 1.0, r, d);
  EXPECT_NEAR(r[0], std::sqrt(100 * eps + (kappa - gamma * gamma) * eps), 1e-12);
  EXPECT_NEAR(r[1], -std::sqrt(eps) * gamma, 1e-12);
  // SignedCoulombRoot is continuous across its series branch |v / eps| = 1e-4.
  double d_in = 0, d_out = 0;
  const double v_in = 0.999999e-4 * eps, v_out = 1.000001e-4 * eps;
  const double in = SignedCoulombRoot(v_in, eps, &d_in);
  const double out = SignedCoulombRoot(v_out, eps, &d_out);
  EXPECT_NEAR(out, in + 0.5 * (d_in + d_out) * (v_out - v_in), 1e-15 * std::sqrt(eps));
  EXPECT_NEAR(d_in, d_out, 1e-8 / std::sqrt(eps));
  EXPECT_EQ(SignedCoulombRoot(v_in, eps, nullptr), in);  // the derivative is optional
}

TEST(CoulombResidualPair, GaussNewtonCurvatureInTheTransition) {
  // The pair exists to give Gauss-Newton curvature sum r_k'^2 where the true curvature of
  // (r_0^2 + r_1^2) / 2, i.e. f''(x) / (2 eps), is largest (|x| < 1.2). Check that it is never
  // zero there (a single shifted root has r_0' = 0 where f'(x) = sigma) and report the ratio.
  const double eps = 0.05;
  double lo = 1e300, hi = 0;
  for (const double sigma : {1.0, -1.0}) {
    for (int s = 0; s <= 2400; ++s) {
      const double x = -1.2 + 2.4 * s / 2400;
      double r[2], d[2];
      CoulombResidualPair(x * eps, eps, sigma, r, d);
      const double gn = d[0] * d[0] + d[1] * d[1];
      const double th = std::tanh(x), sech2 = 1 - th * th;
      const double f2 = 2 * sech2 * (1 - x * th);  // f''(x), f = x tanh x
      EXPECT_GT(gn, 0.0) << "sigma " << sigma << " x " << x;
      if (std::abs(x) <= 1.0) {  // f'' -> 0 at |x| = 1.1997, where any ratio diverges
        lo = std::min(lo, gn / (f2 / (2 * eps)));
        hi = std::max(hi, gn / (f2 / (2 * eps)));
      }
    }
  }
  std::printf("[ coulomb ] Gauss-Newton / true curvature for |x| <= 1: %.3f .. %.3f\n", lo, hi);
}

}  // namespace
}  // namespace ecotraj::ocp

namespace ecotraj::ocp {
namespace {

/// Residuals and row-major Jacobian (rows x (slots n)) of one cost at `free`.
void EvaluateDense(const CollocationCost& cost, const CollocationNode& node,
                   const std::vector<int>& slots, Eigen::MatrixXd& free, Eigen::VectorXd* r,
                   Eigen::MatrixXd* jac) {
  const int n = static_cast<int>(free.rows());
  const int rows = cost.num_residuals();
  std::vector<double*> blocks;
  for (int k : slots) blocks.push_back(free.col(node.first + k - 2).data());
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jb(
      slots.size(),
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>(rows, n));
  std::vector<double*> jp;
  for (auto& m : jb) jp.push_back(m.data());
  r->resize(rows);
  ASSERT_TRUE(cost.Evaluate(blocks.data(), r->data(), jp.data()));
  jac->resize(rows, n * slots.size());
  for (size_t b = 0; b < slots.size(); ++b) jac->middleCols(b * n, n) = jb[b];
  // The residual-only evaluation (RNEA instead of its derivatives) gives the same residuals.
  Eigen::VectorXd r_only(rows);
  ASSERT_TRUE(cost.Evaluate(blocks.data(), r_only.data(), nullptr));
  EXPECT_LE((r_only - *r).norm(), 1e-12 * std::max(1.0, r->norm()));
}

// The compressed layout: the same cost and gradient J^T r as the full one at every node, and
// J^T J with the friction energy's own curvature (collocation_cost.h), for every shipped robot
// (the UR5e with viscous and Coulomb friction, sigma = +-1 and 0), with and without hinge rows;
// SetTask re-targets a cost exactly as a new one.
TEST(CollocationCost, CompressedLayoutHasTheSameCostGradientAndTheFrictionCurvature) {
  std::mt19937 rng(11);
  for (const RobotCase& rc : Cases()) {
    SCOPED_TRACE(rc.name);
    const dynamics::Robot robot = dynamics::LoadRobot(rc.name);
    const dynamics::Model& model = robot.model;
    const int n = model.nv();
    for (int trial = 0; trial < 3; ++trial) {
      Task task = RandomTask(model, rc.centre, rc.radius, rc.tf_lo, rc.tf_hi, rng);
      if (trial == 2) task.qf(0) = task.q0(0);  // sigma = 0 on joint 0
      const Task other = RandomTask(model, rc.centre, rc.radius, rc.tf_lo, rc.tf_hi, rng);
      ResidualSplineTrajectory trajectory(task, 5, 12);
      const int num_free = trajectory.num_free();
      Eigen::MatrixXd free = 0.3 * Eigen::MatrixXd::Random(n, num_free);
      const CollocationGrid grid(trajectory.basis(), 4);
      const double mu = 3.0, lambda = 0.2;
      std::vector<LimitHinge> hinges(2);
      hinges[0].kind = LimitKind::kTorque;
      hinges[0].bound = 0.0;  // active
      hinges[0].lambda = &lambda;
      hinges[1].joint = n - 1;
      hinges[1].kind = LimitKind::kVelocity;
      hinges[1].sign = -1.0;
      hinges[1].lambda = &lambda;
      for (const CollocationNode& node : grid.nodes()) {
        const std::vector<int> slots = SlotsOf(node, 5, num_free);
        if (slots.empty()) continue;
        for (bool with_hinges : {false, true}) {
          const std::vector<LimitHinge> h = with_hinges ? hinges : std::vector<LimitHinge>{};
          const CollocationCost full(model, task, node, slots, h, &mu, true, false);
          CollocationCost compressed(model, other, node, slots, h, &mu, true, true);
          compressed.SetTask(task);
          Eigen::VectorXd rf, rc2;
          Eigen::MatrixXd jf, jc;
          EvaluateDense(full, node, slots, free, &rf, &jf);
          EvaluateDense(compressed, node, slots, free, &rc2, &jc);
          const double scale = std::max(1e-300, rf.squaredNorm());
          EXPECT_NEAR(rc2.squaredNorm(), rf.squaredNorm(), 1e-12 * scale);
          const Eigen::VectorXd gf = jf.transpose() * rf, gc = jc.transpose() * rc2;
          EXPECT_LE((gf - gc).norm(), 1e-12 * std::max(1.0, gf.norm()));
          // J^T J: the torque (and hinge) rows' part, plus H_i a a^T per friction joint with
          // H_i from the friction energy c_i(v) = (w/2) (f_v v^2 + f_c eps (x tanh x - sigma
          // x + kappa)), x = v / eps, differentiated numerically here, plus the curvature the
          // Coulomb torque f_c tanh(v_i / eps) inside u_i gives the torque and torque-hinge
          // rows: (d cost / d u_i) times its second derivative, also numerical.
          const Eigen::MatrixXd hf = jf.transpose() * jf, hc = jc.transpose() * jc;
          const int rows_full = full.num_residuals(), nh = static_cast<int>(h.size());
          Eigen::MatrixXd expected = jf.topRows(n).transpose() * jf.topRows(n) +
                                     jf.bottomRows(nh).transpose() * jf.bottomRows(nh);
          EXPECT_EQ(rows_full - nh > n, true);
          trajectory.SetFreeCoefficients(free);
          Eigen::VectorXd q(n), v(n), a(n);
          trajectory.Evaluate(node.xi * task.tf, q, v, a);
          const double w = node.weight * task.tf;
          dynamics::Data data(model);
          const Eigen::VectorXd u = dynamics::Rnea(model, data, q, v, a);
          for (int i = 0; i < n; ++i) {
            const dynamics::Actuator& act = model.actuators[i];
            if (!(act.viscous_friction > 0.0 || act.coulomb_friction > 0.0)) continue;
            const double eps = act.coulomb_smoothing;
            const double dq = task.qf(i) - task.q0(i);
            const double sigma = dq > 0 ? 1.0 : (dq < 0 ? -1.0 : 0.0);
            auto energy = [&](double vi) {
              double c = 0.5 * w * act.viscous_friction * vi * vi;
              if (act.coulomb_friction > 0.0) {
                const double x = vi / eps;
                c += 0.5 * w * act.coulomb_friction * eps *
                     (x * std::tanh(x) - (sigma != 0.0 ? sigma * x - kCoulombPairShift : 0.0));
              }
              return c;
            };
            const double hstep = 1e-4 * (act.coulomb_friction > 0.0 ? eps : 1.0);
            const double c0 = energy(v(i)), cp = energy(v(i) + hstep), cm = energy(v(i) - hstep);
            const double c1 = (cp - cm) / (2 * hstep), c2 = (cp - 2 * c0 + cm) / (hstep * hstep);
            double torque_curvature = 0.0;
            if (act.coulomb_friction > 0.0) {
              double cost_by_torque = w * act.r * u(i);
              // hinges[0]: torque of joint 0, sign +1, scale 1, residual sqrt(mu) (g + l / mu).
              if (with_hinges && i == hinges[0].joint && u(i) + lambda / mu > 0.0) {
                cost_by_torque += mu * (u(i) + lambda / mu);
              }
              const double hv = 1e-3 * eps;
              auto coulomb = [&](double vi) { return act.FrictionTorque(vi); };
              torque_curvature = cost_by_torque *
                                 (coulomb(v(i) + hv) - 2 * coulomb(v(i)) + coulomb(v(i) - hv)) /
                                 (hv * hv);
            }
            const double curvature = act.coulomb_friction > 0.0
                                         ? std::max(c2 + torque_curvature, c1 * c1 / (2 * c0))
                                         : w * act.viscous_friction;
            Eigen::VectorXd dir = Eigen::VectorXd::Zero(n * slots.size());
            for (size_t b = 0; b < slots.size(); ++b) {
              dir(b * n + i) = node.n1[slots[b]] / task.tf;
            }
            expected += curvature * dir * dir.transpose();
          }
          EXPECT_LE((expected - hc).norm(), 1e-5 * std::max(1.0, hf.norm()));
          // Hinge rows are the same rows in both layouts.
          if (with_hinges) {
            EXPECT_EQ(rf.tail(2), rc2.tail(2));
            EXPECT_EQ(jf.bottomRows(2), jc.bottomRows(2));
          }
          const int friction = static_cast<int>(std::count_if(
              model.actuators.begin(), model.actuators.end(), [](const dynamics::Actuator& act) {
                return act.viscous_friction > 0.0 || act.coulomb_friction > 0.0;
              }));
          EXPECT_EQ(compressed.num_residuals(),
                    n + friction + (friction > 0 ? 1 : 0) + static_cast<int>(h.size()));
        }
      }
    }
  }
}

}  // namespace
}  // namespace ecotraj::ocp
