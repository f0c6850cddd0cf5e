// The oracle (contract and method: min_energy_problem.h): the workspace kept between solves, the
// unconstrained Ceres solve, and the augmented-Lagrangian outer loop that holds the joint limits.
#include "ecotraj/ocp/min_energy_problem.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/rnea_derivatives.h"
#include "ecotraj/ocp/collocation_cost.h"

namespace ecotraj::ocp {

bool OracleOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "OracleOptions: " + m;
    return false;
  };
  // Degree 1 has velocity jumps at the knots: no trajectory an arm can follow.
  if (degree < 2 || degree > BSplineBasis::kMaxDegree) return fail("degree must be in [2, 7]");
  if (segments < 1 || segments > kMaxSegments) {
    return fail("segments = " + std::to_string(segments) + " must be in [1, " +
                std::to_string(kMaxSegments) + "]");
  }
  if (!(knot_grading >= 0.0 && knot_grading < 1.0)) return fail("knot_grading must be in [0, 1)");
  if (segments + degree < 5) return fail("segments + degree must be >= 5 (no free coefficient)");
  if (quadrature_points < 0 || quadrature_points > 16) {
    return fail("quadrature_points must be in [0, 16]");
  }
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  for (double x : {function_tolerance, gradient_tolerance, parameter_tolerance}) {
    if (!std::isfinite(x) || x < 0.0) return fail("tolerances must be finite and >= 0");
  }
  if (!(max_solver_time_s > 0.0)) return fail("max_solver_time_s must be > 0");
  std::string why;
  if (!verification.IsValid(&why)) return fail(why);
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!energy.IsValid(&why)) return fail("energy: " + why);
  if (!limit_check.IsValid(&why)) return fail(why);
  if (!(std::isfinite(limits_tolerance) && limits_tolerance > 0.0)) {
    return fail("limits_tolerance must be finite and > 0");
  }
  if (limits_max_outer_iterations < 1) return fail("limits_max_outer_iterations must be >= 1");
  if (!(limits_max_penalty_growth >= 1.0 && std::isfinite(limits_max_penalty_growth))) {
    return fail("limits_max_penalty_growth must be finite and >= 1");
  }
  if (!(limits_candidate_band >= 0.0 && std::isfinite(limits_candidate_band))) {
    return fail("limits_candidate_band must be finite and >= 0");
  }
  return true;
}

int OracleOptions::QuadraturePoints() const {
  return quadrature_points > 0 ? quadrature_points : std::max(2, degree - 1);
}

const char* ToString(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged:
      return "converged";
    case SolveStatus::kNoConvergence:
      return "no_convergence";
    case SolveStatus::kFailed:
      return "failed";
    case SolveStatus::kVerificationFailed:
      return "verification_failed";
    case SolveStatus::kInfeasible:
      return "infeasible";
  }
  return "unknown";
}

MinEnergyOracle::MinEnergyOracle(const dynamics::Robot& robot, const OracleOptions& options)
    : robot_(robot), options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw InvalidArgument(why);
}

OracleSolution MinEnergyOracle::Solve(const Task& task, OracleWorkspace* workspace) const {
  const int n = robot_.model.nv();
  return SolveFromCoefficients(
      task, Eigen::MatrixXd::Zero(n, options_.segments + options_.degree - 4), workspace);
}

OracleSolution MinEnergyOracle::Solve(const Task& task, const Trajectory& warm_start,
                                      OracleWorkspace* workspace) const {
  std::string why;
  if (!CheckTask(robot_.model, task, &why)) throw InvalidArgument(why);
  if (warm_start.nv() != robot_.model.nv() ||
      std::abs(warm_start.tf() - task.tf) > 1e-12 * task.tf) {
    throw InvalidArgument("warm start does not match the task (size or tf)");
  }
  ResidualSplineTrajectory fit(task, options_.degree, options_.segments, options_.knot_grading);
  fit.FitTo(warm_start, /*samples_per_segment=*/3);
  return SolveFromCoefficients(task, fit.FreeCoefficients(), workspace);
}

namespace {

ceres::Solver::Options MakeSolverOptions(const OracleOptions& options, int unknowns) {
  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  switch (options.linear_solver) {
    case OracleOptions::LinearSolver::kAuto:
      solver_options.linear_solver_type =
          unknowns <= 40 ? ceres::DENSE_NORMAL_CHOLESKY : ceres::SPARSE_NORMAL_CHOLESKY;
      break;
    case OracleOptions::LinearSolver::kDenseNormalCholesky:
      solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
      break;
    case OracleOptions::LinearSolver::kDenseQr:
      solver_options.linear_solver_type = ceres::DENSE_QR;
      break;
    case OracleOptions::LinearSolver::kSparseNormalCholesky:
      solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      break;
  }
  solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.max_solver_time_in_seconds = options.max_solver_time_s;
  solver_options.num_threads = options.num_threads;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  // The columns' scales are alike (coefficients in rad); the scaling pass costs ~2.5 % of the
  // UR5e solve and changes neither the iterations nor the optima on the benchmark tasks.
  solver_options.jacobi_scaling = false;
  return solver_options;
}

// The constrained solves' cap on the Levenberg-Marquardt damping diagonal (SolveFromCoefficients;
// chosen on the limits benchmark's 16 UR5e tasks: 1e2, 1e3, 1e4 give
// 25.3, 21.8, 21.9 iterations per task against 30.6 uncapped).
constexpr double kHingeMaxLmDiagonal = 1e3;

SolveStatus StatusOf(const ceres::Solver::Summary& summary) {
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS:
      return SolveStatus::kConverged;
    case ceres::NO_CONVERGENCE:
      return SolveStatus::kNoConvergence;
    default:
      return SolveStatus::kFailed;
  }
}

// A point where the problem has residuals: a Gauss node (energy and, in the constrained solve,
// limits) or a breakpoint (limits only). `slots` and `columns` are the basis slots in the support
// and their free coefficient columns.
struct Point {
  CollocationNode node;
  bool energy = true;
  std::vector<int> slots, columns;
};

Point MakePoint(const CollocationNode& node, bool energy, int degree, int num_free) {
  Point p;
  p.node = node;
  p.energy = energy;
  for (int k = 0; k <= degree; ++k) {
    const int j = node.first + k - 2;  // free column index
    if (j >= 0 && j < num_free) {
      p.slots.push_back(k);
      p.columns.push_back(j);
    }
  }
  return p;
}

// The friction rows a model's costs are built with (CollocationCost): joint i has a viscous
// (bit 0) and a Coulomb (bit 1) row when its coefficient is positive.
std::vector<char> FrictionLayout(const dynamics::Model& model) {
  std::vector<char> layout(model.nv());
  for (int i = 0; i < model.nv(); ++i) {
    const dynamics::Actuator& a = model.actuators[i];
    layout[i] =
        static_cast<char>((a.viscous_friction > 0.0 ? 1 : 0) | (a.coulomb_friction > 0.0 ? 2 : 0));
  }
  return layout;
}

}  // namespace

struct OracleWorkspace::Impl {
  // What the problem was built for. The costs read every numerical value of the model live; only
  // its size and friction layout fix the rows.
  const dynamics::Model* model = nullptr;
  std::vector<char> friction;
  int degree = 0, segments = 0, quadrature = 0;
  double grading = 0.0;

  std::vector<Point> points;            // the Gauss nodes and their supports
  Eigen::MatrixXd x;                    // n x num_free; parameter block j is column j
  std::vector<CollocationCost*> costs;  // every node's, owned by `problem`'s StackedCosts
  // The evaluation callback of `problem` and of the constrained solves' problems (one solve at a
  // time): their costs skip the Jacobian after a budget-limited solve's last iteration.
  FinalJacobianSkip skip;
  ceres::Problem problem;

  static ceres::Problem::Options ProblemOptions(FinalJacobianSkip* skip) {
    ceres::Problem::Options options;
    options.evaluation_callback = skip;
    return options;
  }

  Impl(const dynamics::Model& m, const OracleOptions& o)
      : model(&m),
        friction(FrictionLayout(m)),
        degree(o.degree),
        segments(o.segments),
        quadrature(o.QuadraturePoints()),
        grading(o.knot_grading),
        problem(ProblemOptions(&skip)) {
    const int n = m.nv();
    const BSplineBasis basis(degree, segments, grading);
    const int num_free = basis.num_basis() - 4;
    x = Eigen::MatrixXd::Zero(n, num_free);
    Task placeholder;  // re-targeted by SetTask before every solve
    placeholder.q0 = placeholder.qf = Eigen::VectorXd::Zero(n);
    placeholder.tf = 1.0;
    const CollocationGrid grid(basis, quadrature);
    points.reserve(grid.nodes().size());
    for (const CollocationNode& node : grid.nodes()) {
      points.push_back(MakePoint(node, true, degree, num_free));
    }
    // One residual block per run of points with the same support (the Gauss nodes of one
    // interval): StackedCost.
    std::vector<double*> blocks;
    for (size_t p = 0; p < points.size();) {
      size_t end = p + 1;
      while (end < points.size() && points[end].columns == points[p].columns) ++end;
      if (!points[p].columns.empty()) {
        std::vector<std::unique_ptr<CollocationCost>> parts;
        for (size_t k = p; k < end; ++k) {
          parts.push_back(std::make_unique<CollocationCost>(
              m, placeholder, points[k].node, points[k].slots, std::vector<LimitHinge>{}, nullptr,
              true, /*compressed=*/true));
          parts.back()->SetFinalJacobianSkip(&skip);
          costs.push_back(parts.back().get());
        }
        blocks.clear();
        for (int j : points[p].columns) blocks.push_back(x.col(j).data());
        problem.AddResidualBlock(new StackedCost(std::move(parts)), nullptr, blocks);
      }
      p = end;
    }
  }

  bool Matches(const dynamics::Model& m, const OracleOptions& o) const {
    return model == &m && degree == o.degree && segments == o.segments &&
           quadrature == o.QuadraturePoints() && grading == o.knot_grading &&
           friction == FrictionLayout(m);
  }

  void SetTask(const Task& task) {
    for (CollocationCost* c : costs) c->SetTask(task);
  }
};

OracleWorkspace::OracleWorkspace() = default;
OracleWorkspace::~OracleWorkspace() = default;
OracleWorkspace::OracleWorkspace(OracleWorkspace&&) noexcept = default;
OracleWorkspace& OracleWorkspace::operator=(OracleWorkspace&&) noexcept = default;

namespace {

// One limit g <= 0 at one point (the hinge row without its multiplier).
struct Constraint {
  int point = 0;
  LimitHinge hinge;
};

// The augmented-Lagrangian state over every constraint of every point.
struct OuterState {
  std::vector<Constraint> constraints;
  std::vector<double> lambda, g;
  double mu = 1.0;
  // Tightening of each joint's limits (torque and velocity: relative; position: rad) when the
  // dense check finds an excess between the points.
  std::vector<double> margin_torque, margin_velocity, margin_position;
};

double Bound(const dynamics::JointLimits& l, LimitKind kind, double sign, const OuterState& st,
             int i) {
  switch (kind) {
    case LimitKind::kTorque:
      return l.effort * (1.0 - st.margin_torque[i]);
    case LimitKind::kVelocity:
      return l.velocity * (1.0 - st.margin_velocity[i]);
    case LimitKind::kPosition:
      return (sign > 0 ? l.upper : -l.lower) - st.margin_position[i];
  }
  return 0.0;
}

// g of every constraint at the trajectory's current coefficients.
void EvaluateConstraints(const dynamics::Model& model, const ResidualSplineTrajectory& trajectory,
                         const std::vector<Point>& points, OuterState* st) {
  const int n = model.nv();
  dynamics::Data data(model);
  Eigen::VectorXd q(n), v(n), a(n);
  int last_point = -1;
  for (size_t c = 0; c < st->constraints.size(); ++c) {
    Constraint& con = st->constraints[c];
    if (con.point != last_point) {
      trajectory.Evaluate(points[con.point].node.xi * trajectory.tf(), q, v, a);
      dynamics::Rnea(model, data, q, v, a);
      last_point = con.point;
    }
    LimitHinge& h = con.hinge;
    h.bound = Bound(model.limits[h.joint], h.kind, h.sign, *st, h.joint);
    const double x = h.kind == LimitKind::kTorque     ? data.tau(h.joint)
                     : h.kind == LimitKind::kVelocity ? v(h.joint)
                                                      : q(h.joint);
    const double g = (h.sign * x - h.bound) / h.scale;
    st->g[c] = std::isfinite(g) ? g : std::numeric_limits<double>::infinity();
  }
}

// The largest violation max(0, g).
double MaxViolation(const OuterState& st) {
  double worst = 0.0;
  for (double g : st.g) worst = std::max(worst, g);
  return worst;
}

// The PHR optimality measure of the constraints, max |max(g, -lambda / mu)|: the violation,
// and the slack of every limit that still carries a multiplier (0 at a KKT point).
double KktViolation(const OuterState& st) {
  double worst = 0.0;
  for (size_t c = 0; c < st.g.size(); ++c) {
    worst = std::max(worst, std::abs(std::max(st.g[c], -st.lambda[c] / st.mu)));
  }
  return worst;
}

}  // namespace

OracleSolution MinEnergyOracle::SolveFromCoefficients(const Task& task, const Eigen::MatrixXd& free,
                                                      OracleWorkspace* workspace) const {
  auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const dynamics::Model& model = robot_.model;
  std::string why;
  if (!CheckTask(model, task, &why)) throw InvalidArgument(why);
  const int n = model.nv();
  auto trajectory = std::make_shared<ResidualSplineTrajectory>(
      task, options_.degree, options_.segments, options_.knot_grading);
  const int num_free = trajectory->num_free();
  if (free.rows() != n || free.cols() != num_free || !free.allFinite()) {
    throw InvalidArgument("initial coefficients must be a finite " + std::to_string(n) + " x " +
                          std::to_string(num_free) + " matrix");
  }

  OracleSolution solution;
  solution.trajectory = trajectory;
  if (options_.prior_energy) {
    const auto energy_start = std::chrono::steady_clock::now();
    const ResidualSplineTrajectory prior(task, options_.degree, options_.segments,
                                         options_.knot_grading);
    solution.prior_energy = EvaluateEnergy(model, prior, options_.energy);
    solution.energy_time_s +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - energy_start).count();
  }

  start = std::chrono::steady_clock::now();  // solve_time_s: the set-up, solves, limit checks
  OracleWorkspace local;
  OracleWorkspace& ws = workspace ? *workspace : local;
  if (!ws.impl_ || !ws.impl_->Matches(model, options_)) {
    ws.impl_.reset();  // a Problem refers to its buffer: never two at once
    ws.impl_ = std::make_unique<OracleWorkspace::Impl>(model, options_);
    ++ws.builds_;
  }
  OracleWorkspace::Impl& kept = *ws.impl_;
  kept.SetTask(task);
  // Parameter block j is free column j of x (column-major, so contiguous).
  Eigen::MatrixXd& x = kept.x;
  x = free;
  // The points of the constrained solves: the Gauss nodes, then the breakpoints.
  std::vector<Point> points;

  ceres::Solver::Options solver_options = MakeSolverOptions(options_, n * num_free);
  const double uncapped_lm_diagonal = solver_options.max_lm_diagonal;
  // One Ceres solve from x; hinge rows from `st` (nullptr: the workspace's unconstrained
  // problem) for the constraints flagged in `include`.
  auto solve = [&](OuterState* st, const std::vector<char>* include) {
    solver_options.max_solver_time_in_seconds =
        std::max(1e-3, options_.max_solver_time_s - elapsed());
    ceres::Problem* problem = &kept.problem;
    std::unique_ptr<ceres::Problem> constrained;
    if (st) {
      constrained =
          std::make_unique<ceres::Problem>(OracleWorkspace::Impl::ProblemOptions(&kept.skip));
      problem = constrained.get();
      std::vector<std::vector<LimitHinge>> hinges(points.size());
      for (size_t c = 0; c < st->constraints.size(); ++c) {
        if (!(*include)[c]) continue;
        LimitHinge h = st->constraints[c].hinge;
        h.lambda = &st->lambda[c];
        hinges[st->constraints[c].point].push_back(h);
      }
      // One residual block per support, as in the workspace's problem: the Gauss nodes of an
      // interval and the breakpoint at its start share their coefficient columns.
      std::vector<std::vector<std::unique_ptr<CollocationCost>>> parts;
      std::vector<const std::vector<int>*> supports;
      for (size_t p = 0; p < points.size(); ++p) {
        const Point& pt = points[p];
        if (!pt.energy && hinges[p].empty()) continue;
        if (pt.columns.empty()) continue;
        size_t group = 0;
        while (group < supports.size() && *supports[group] != pt.columns) ++group;
        if (group == supports.size()) {
          supports.push_back(&pt.columns);
          parts.emplace_back();
        }
        parts[group].push_back(std::make_unique<CollocationCost>(
            model, task, pt.node, pt.slots, std::move(hinges[p]), &st->mu, pt.energy,
            /*compressed=*/true));
        parts[group].back()->SetFinalJacobianSkip(&kept.skip);
      }
      std::vector<double*> blocks;
      for (size_t group = 0; group < supports.size(); ++group) {
        blocks.clear();
        for (int j : *supports[group]) blocks.push_back(x.col(j).data());
        problem->AddResidualBlock(new StackedCost(std::move(parts[group])), nullptr, blocks);
      }
    }
    // Levenberg-Marquardt damps each column by its squared norm over the radius; the hinge rows
    // (sqrt(mu) dg/dc) make the columns of an active limit's support large, so steps along the
    // limit, whose curvature is the energy's, were held short until the radius had grown 3x per
    // step from 1e4 (10 inner iterations on the easiest tasks). The constrained solves cap that
    // diagonal (ocp/README.md: 30.6 -> 21.8 iterations on the limits benchmark).
    solver_options.max_lm_diagonal = st ? kHingeMaxLmDiagonal : uncapped_lm_diagonal;
    ceres::Solver::Summary summary;
    kept.skip.Reset(solver_options.max_num_iterations);
    ceres::Solve(solver_options, problem, &summary);
    // summary.iterations[0] is the evaluation at the start point, not a step.
    solution.iterations += std::max(0, static_cast<int>(summary.iterations.size()) - 1);
    return summary;
  };

  ceres::Solver::Summary summary = solve(nullptr, nullptr);
  solution.message = summary.message;
  solution.initial_cost = summary.initial_cost;
  solution.final_cost = summary.final_cost;
  solution.status = StatusOf(summary);
  if (options_.max_iterations == 0) solution.status = SolveStatus::kNoConvergence;
  if (!x.allFinite()) {
    solution.status = SolveStatus::kFailed;
    solution.message = "non-finite coefficients: " + solution.message;
    solution.solve_time_s = elapsed();
    return solution;
  }
  trajectory->SetFreeCoefficients(x);

  const bool limits = options_.limits && HasLimits(model);
  // A solve stopped by its budget still goes on to the limits (a refine from a plan that
  // violates them: learning/planner/refine.h); every solve gets the same iteration budget.
  const bool may_hold = solution.status != SolveStatus::kFailed && options_.max_iterations > 0;
  bool violated = false;
  if (limits) {
    // A violation the check's screen shows is enough to hold the limits (whose every ending
    // checks again); otherwise the check decides and its report stands.
    violated = may_hold && ScreenShowsViolation(model, *trajectory, options_.limit_check);
    if (!violated) {
      solution.limits = CheckLimits(model, *trajectory, options_.limit_check);
      violated = !solution.limits.feasible;
    }
  }
  if (limits && may_hold && violated) {
    // The augmented-Lagrangian outer loop (min_energy_problem.h).
    const auto& basis = trajectory->basis();
    points = kept.points;
    for (int s = 0; s <= basis.segments(); ++s) {
      CollocationNode node;
      node.xi = basis.Breakpoint(s);
      node.first = basis.Evaluate(node.xi, node.n0, node.n1, node.n2);
      points.push_back(MakePoint(node, false, options_.degree, num_free));
    }
    OuterState st;
    st.margin_torque.assign(n, 0.0);
    st.margin_velocity.assign(n, 0.0);
    st.margin_position.assign(n, 0.0);
    for (size_t p = 0; p < points.size(); ++p) {
      for (int i = 0; i < n; ++i) {
        const dynamics::JointLimits& l = model.limits[i];
        auto add = [&](LimitKind kind, double sign, double scale) {
          Constraint c;
          c.point = static_cast<int>(p);
          c.hinge.joint = i;
          c.hinge.kind = kind;
          c.hinge.sign = sign;
          c.hinge.scale = scale;
          st.constraints.push_back(c);
        };
        if (l.has_effort()) {
          add(LimitKind::kTorque, 1.0, l.effort);
          add(LimitKind::kTorque, -1.0, l.effort);
        }
        if (l.has_velocity()) {
          add(LimitKind::kVelocity, 1.0, l.velocity);
          add(LimitKind::kVelocity, -1.0, l.velocity);
        }
        if (l.has_upper()) add(LimitKind::kPosition, 1.0, 1.0);
        if (l.has_lower()) add(LimitKind::kPosition, -1.0, 1.0);
      }
    }
    const size_t m = st.constraints.size();
    st.lambda.assign(m, 0.0);
    st.g.assign(m, 0.0);
    std::vector<char> include(m, 0);
    EvaluateConstraints(model, *trajectory, points, &st);
    double sum_g2 = 0.0;
    for (double g : st.g) sum_g2 += g > 0.0 ? g * g : 0.0;
    const double cost = std::max(summary.final_cost, 1e-12);
    st.mu = std::clamp(10.0 * cost / std::max(sum_g2, 1e-300), cost, 1e4 * cost);
    const double mu_max = st.mu * options_.limits_max_penalty_growth;

    Eigen::MatrixXd best_x = x;
    double best_violation = std::numeric_limits<double>::infinity();
    double previous = KktViolation(st);
    bool done = false;
    LimitCheckOptions strict_check = options_.limit_check;
    strict_check.relative_tolerance *= 0.25;
    strict_check.position_tolerance_rad *= 0.25;
    int tightenings = 0, stalled = 0;
    // Inner solves that converged since the violation last fell: a stall among converged
    // penalty problems is the evidence of infeasibility; among budget-limited ones it is not.
    int stalled_converged = 0;
    bool evidence = false;
    SolveStatus inner = SolveStatus::kConverged;
    std::string inner_message;
    for (int outer = 0; outer < options_.limits_max_outer_iterations && !done; ++outer) {
      for (size_t c = 0; c < m; ++c) {
        include[c] = st.lambda[c] > 0.0 || st.g[c] > -options_.limits_candidate_band;
      }
      const Eigen::MatrixXd x_before = x;
      summary = solve(&st, &include);
      ++solution.outer_iterations;
      inner = StatusOf(summary);
      inner_message = summary.message;
      if (inner == SolveStatus::kFailed || !x.allFinite()) {
        x = x_before;
        inner = SolveStatus::kFailed;
        break;
      }
      trajectory->SetFreeCoefficients(x);
      EvaluateConstraints(model, *trajectory, points, &st);
      const double violation = MaxViolation(st);
      // Stalled: no 1 % gain on the smallest violation for 3 outer iterations while it is
      // still well above the tolerance (the penalty grows meanwhile): infeasible.
      if (violation < 0.99 * best_violation || violation <= 10.0 * options_.limits_tolerance) {
        stalled = 0;
        stalled_converged = 0;
      } else {
        stalled_converged += inner == SolveStatus::kConverged;
        if (++stalled >= 3) {
          evidence = stalled_converged > 0;
          break;
        }
      }
      if (violation < best_violation) {
        best_violation = violation;
        best_x = x;
      }
      const double kkt = KktViolation(st);
      if (kkt <= options_.limits_tolerance) {
        // The dense check with a quarter of the tolerance: an excess between the points above
        // it tightens the limits that show it (twice the excess) and goes on, at most 3 times;
        // then the full tolerance decides.
        const LimitsReport strict = CheckLimits(model, *trajectory, strict_check);
        if (strict.feasible || tightenings >= 3) {
          // Held at a quarter of the tolerance is held at the tolerance: the same report.
          solution.limits =
              strict.feasible ? strict : CheckLimits(model, *trajectory, options_.limit_check);
          done = solution.limits.feasible;
          break;
        }
        ++tightenings;
        for (const ActiveLimit& a : strict.active) {
          if (!a.violated) continue;
          const double excess = a.kind == LimitKind::kPosition ? a.peak : a.peak - 1.0;
          (a.kind == LimitKind::kTorque     ? st.margin_torque
           : a.kind == LimitKind::kVelocity ? st.margin_velocity
                                            : st.margin_position)[a.joint] += 2.0 * excess;
        }
        EvaluateConstraints(model, *trajectory, points, &st);
        previous = KktViolation(st);
        continue;
      }
      for (size_t c = 0; c < m; ++c) st.lambda[c] = std::max(0.0, st.lambda[c] + st.mu * st.g[c]);
      if (kkt > 0.25 * previous) {
        if (st.mu >= mu_max) {  // no progress at the largest penalty: infeasible
          evidence = inner == SolveStatus::kConverged || stalled_converged > 0;
          break;
        }
        st.mu *= 10.0;
      }
      previous = kkt;
      if (elapsed() > options_.max_solver_time_s) {
        inner = SolveStatus::kNoConvergence;
        inner_message = "time budget exhausted";
        break;
      }
    }
    solution.final_cost = summary.final_cost;
    if (done) {
      solution.status = inner;
      solution.message = inner_message;
    } else if (inner == SolveStatus::kFailed) {
      solution.status = SolveStatus::kFailed;
      solution.message = "constrained solve failed: " + inner_message;
    } else {
      // The iterate with the smallest violation. Infeasible only when the last inner solve
      // converged; a budget that ran out proves nothing.
      x = best_x;
      trajectory->SetFreeCoefficients(x);
      solution.limits = CheckLimits(model, *trajectory, options_.limit_check);
      solution.status = evidence || inner == SolveStatus::kConverged ? SolveStatus::kInfeasible
                                                                     : SolveStatus::kNoConvergence;
      std::ostringstream os;
      os << (solution.status == SolveStatus::kInfeasible ? "limits not met"
                                                         : "limits not met within the budget")
         << ": smallest violation reached " << best_violation << " at the collocation points, "
         << solution.limits.max_violation() << " on the dense check (torque ratio "
         << solution.limits.max_torque_ratio << ", velocity ratio "
         << solution.limits.max_velocity_ratio << ", position "
         << solution.limits.max_position_violation_rad << " rad)";
      if (solution.status != SolveStatus::kInfeasible) os << "; last solve: " << inner_message;
      solution.message = os.str();
    }
    trajectory->SetFreeCoefficients(x);
    if (inner == SolveStatus::kFailed && !done) {
      solution.limits = CheckLimits(model, *trajectory, options_.limit_check);
    }
  }
  // The rule: never converged with a limit exceeded beyond the tolerance.
  if (limits && solution.status == SolveStatus::kConverged && !solution.limits.feasible) {
    solution.status = SolveStatus::kInfeasible;
    solution.message =
        "limits exceeded on the dense check by " + std::to_string(solution.limits.max_violation());
  }
  solution.solve_time_s = elapsed();
  if (options_.solution_energy || options_.verify) {  // the verifier compares with it
    solution.energy = EvaluateEnergy(model, *trajectory, options_.energy);
    solution.energy_time_s += elapsed() - solution.solve_time_s;
  }
  if (options_.verify) {
    solution.verification =
        VerifyBySimulation(robot_, *trajectory, options_.verification, solution.energy.energy_j);
    solution.verified = true;
    if (solution.status == SolveStatus::kConverged && !solution.verification.passed) {
      solution.status = SolveStatus::kVerificationFailed;
      solution.message = "verification failed: " + solution.verification.failure;
    }
  }
  return solution;
}

}  // namespace ecotraj::ocp
