#include "ecotraj/ocp/min_energy_problem.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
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
  }
  return "unknown";
}

MinEnergyOracle::MinEnergyOracle(const dynamics::Robot& robot, const OracleOptions& options)
    : robot_(robot), options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw InvalidArgument(why);
}

OracleSolution MinEnergyOracle::Solve(const Task& task) const {
  const int n = robot_.model.nv();
  return SolveFromCoefficients(task,
                               Eigen::MatrixXd::Zero(n, options_.segments + options_.degree - 4));
}

OracleSolution MinEnergyOracle::Solve(const Task& task, const Trajectory& warm_start) const {
  std::string why;
  if (!CheckTask(robot_.model, task, &why)) throw InvalidArgument(why);
  if (warm_start.nv() != robot_.model.nv() ||
      std::abs(warm_start.tf() - task.tf) > 1e-12 * task.tf) {
    throw InvalidArgument("warm start does not match the task (size or tf)");
  }
  ResidualSplineTrajectory fit(task, options_.degree, options_.segments, options_.knot_grading);
  fit.FitTo(warm_start);
  return SolveFromCoefficients(task, fit.FreeCoefficients());
}

OracleSolution MinEnergyOracle::SolveFromCoefficients(const Task& task,
                                                      const Eigen::MatrixXd& free) const {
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
  {
    const ResidualSplineTrajectory prior(task, options_.degree, options_.segments,
                                         options_.knot_grading);
    solution.prior_energy = EvaluateEnergy(model, prior, options_.energy);
  }

  // Parameter blocks: the free coefficient columns, contiguous (column-major).
  Eigen::MatrixXd x = free;
  ceres::Problem problem;
  const CollocationGrid grid(trajectory->basis(), options_.QuadraturePoints());
  // Parameter block j is free column j of x (column-major, so contiguous).
  for (const CollocationNode& node : grid.nodes()) {
    std::vector<int> slots;
    std::vector<double*> blocks;
    for (int k = 0; k <= options_.degree; ++k) {
      const int j = node.first + k - 2;  // free column index
      if (j >= 0 && j < num_free) {
        slots.push_back(k);
        blocks.push_back(x.col(j).data());
      }
    }
    problem.AddResidualBlock(new CollocationCost(model, task, node, slots), nullptr, blocks);
  }

  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  const int unknowns = n * num_free;
  switch (options_.linear_solver) {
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
  solver_options.max_num_iterations = options_.max_iterations;
  solver_options.function_tolerance = options_.function_tolerance;
  solver_options.gradient_tolerance = options_.gradient_tolerance;
  solver_options.parameter_tolerance = options_.parameter_tolerance;
  solver_options.max_solver_time_in_seconds = options_.max_solver_time_s;
  solver_options.num_threads = options_.num_threads;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;

  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);

  solution.message = summary.message;
  // summary.iterations[0] is the evaluation at the start point, not a step.
  solution.iterations = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
  solution.solve_time_s = summary.total_time_in_seconds;
  solution.initial_cost = summary.initial_cost;
  solution.final_cost = summary.final_cost;
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS:
      solution.status = SolveStatus::kConverged;
      break;
    case ceres::NO_CONVERGENCE:
      solution.status = SolveStatus::kNoConvergence;
      break;
    default:
      solution.status = SolveStatus::kFailed;
      break;
  }
  if (options_.max_iterations == 0) solution.status = SolveStatus::kNoConvergence;
  if (!x.allFinite()) {
    solution.status = SolveStatus::kFailed;
    solution.message = "non-finite coefficients: " + solution.message;
    return solution;
  }
  trajectory->SetFreeCoefficients(x);
  solution.energy = EvaluateEnergy(model, *trajectory, options_.energy);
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
