#include "ecotraj/ocp/ipopt/ipopt_oracle.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/ipopt/backend.h"
#include "ecotraj/ocp/ipopt/transcription.h"
#include "ecotraj/ocp/residual_spline.h"

namespace ecotraj::ocp {

bool IpoptOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "IpoptOptions: " + m;
    return false;
  };
  if (intervals < 2 || intervals > kMaxIntervals) {
    return fail("intervals = " + std::to_string(intervals) + " must be in [2, " +
                std::to_string(kMaxIntervals) + "]");
  }
  if (!(grading >= 0.0 && grading < 1.0)) return fail("grading must be in [0, 1)");
  if (hessian != Hessian::kExact && hessian != Hessian::kLimitedMemory) {
    return fail("unknown hessian");
  }
  if (objective != Objective::kWorkIdentity && objective != Objective::kNodePower) {
    return fail("unknown objective");
  }
  if (!(std::isfinite(tolerance) && tolerance > 0.0)) return fail("tolerance must be > 0");
  if (!(std::isfinite(constraint_tolerance) && constraint_tolerance > 0.0)) {
    return fail("constraint_tolerance must be > 0");
  }
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (!(max_solver_time_s > 0.0)) return fail("max_solver_time_s must be > 0");
  if (!(std::isfinite(hessian_step) && hessian_step > 0.0 && hessian_step < 0.1)) {
    return fail("hessian_step must be in (0, 0.1)");
  }
  if (print_level < 0 || print_level > 12) return fail("print_level must be in [0, 12]");
  if (!(std::isfinite(warm_start_mu_init) && warm_start_mu_init > 0.0)) {
    return fail("warm_start_mu_init must be > 0");
  }
  std::string why;
  if (!energy.IsValid(&why)) return fail("energy: " + why);
  if (!verification.IsValid(&why)) return fail(why);
  if (!limit_check.IsValid(&why)) return fail(why);
  return true;
}

const char* ToString(IpoptOptions::Hessian hessian) {
  return hessian == IpoptOptions::Hessian::kExact ? "exact" : "limited-memory";
}

bool IpoptAvailable() { return ipopt_detail::BackendAvailable(); }

std::string IpoptVersion() { return ipopt_detail::BackendVersion(); }

IpoptOracle::IpoptOracle(const dynamics::Robot& robot, const IpoptOptions& options)
    : robot_(robot), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw InvalidArgument(why);
  if (!IpoptAvailable()) {
    throw Error(
        "this ecotraj was built without IPOPT (configure with coinor-libipopt-dev installed "
        "and -DECOTRAJ_IPOPT=ON); the IPOPT peer of the oracle is not available");
  }
}

namespace {

OracleSolution SolveFrom(const dynamics::Robot& robot, const IpoptOptions& options,
                         const Task& task, const Trajectory* warm_start) {
  const dynamics::Model& model = robot.model;
  const bool limits = options.limits && HasLimits(model);
  ipopt_detail::Transcription nlp(model, task, options.intervals, limits, options.hessian_step,
                                  options.objective == IpoptOptions::Objective::kWorkIdentity,
                                  options.grading);
  OracleSolution solution;
  // The prior: zero residual on the same spline family.
  const ResidualSplineTrajectory prior(task, 3, options.intervals, options.grading);
  solution.prior_energy = EvaluateEnergy(model, prior, options.energy);

  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  std::vector<double> x0 = nlp.Sample(warm_start ? *warm_start : prior);
  // A limit held at the nodes may be exceeded between them (the dense check): its bound at the
  // nodes is then tightened by twice the excess and the problem solved again from the last
  // solution, at most kMaxTightenings times (as the oracle does, min_energy_problem.h).
  constexpr int kMaxTightenings = 3;
  bool warm = warm_start != nullptr;
  for (int round = 0;; ++round) {
    ipopt_detail::BackendResult r = ipopt_detail::RunIpopt(nlp, x0, options, warm);
    solution.status = r.status;
    solution.message = r.message;
    solution.iterations += r.iterations;
    if (round == 0) solution.initial_cost = r.initial_objective;
    solution.final_cost = r.final_objective;
    bool finite = static_cast<int>(r.x.size()) == nlp.num_variables();
    for (double x : r.x) finite = finite && std::isfinite(x);
    if (!finite) {
      solution.status = SolveStatus::kFailed;
      solution.message = "no finite iterate: " + r.message;
      solution.trajectory = std::make_shared<ResidualSplineTrajectory>(prior);
      solution.solve_time_s = elapsed();
      return solution;
    }
    solution.trajectory = nlp.ToTrajectory(r.x.data());
    if (!limits) break;
    solution.limits = CheckLimits(model, *solution.trajectory, options.limit_check);
    if (solution.status != SolveStatus::kConverged || solution.limits.feasible) break;
    if (round == kMaxTightenings) {
      solution.status = SolveStatus::kInfeasible;
      std::ostringstream os;
      os << r.message << ", but limits exceeded between the nodes on the dense check by "
         << solution.limits.max_violation() << " after " << kMaxTightenings
         << " tightenings of their bounds at the nodes";
      solution.message = os.str();
      break;
    }
    for (const ActiveLimit& a : solution.limits.active) {
      if (!a.violated) continue;
      nlp.TightenLimit(a.joint, a.kind,
                       2.0 * (a.kind == LimitKind::kPosition ? a.peak : a.peak - 1.0));
    }
    x0 = std::move(r.x);
    warm = true;
  }
  solution.energy = EvaluateEnergy(model, *solution.trajectory, options.energy);
  solution.solve_time_s = elapsed();
  if (options.verify) {
    solution.verification = VerifyBySimulation(robot, *solution.trajectory, options.verification,
                                               solution.energy.energy_j);
    solution.verified = true;
    if (solution.status == SolveStatus::kConverged && !solution.verification.passed) {
      solution.status = SolveStatus::kVerificationFailed;
      solution.message = "verification failed: " + solution.verification.failure;
    }
  }
  return solution;
}

}  // namespace

OracleSolution IpoptOracle::Solve(const Task& task) const {
  std::string why;
  if (!CheckTask(robot_.model, task, &why)) throw InvalidArgument(why);
  return SolveFrom(robot_, options_, task, nullptr);
}

OracleSolution IpoptOracle::Solve(const Task& task, const Trajectory& warm_start) const {
  std::string why;
  if (!CheckTask(robot_.model, task, &why)) throw InvalidArgument(why);
  if (warm_start.nv() != robot_.model.nv() ||
      std::abs(warm_start.tf() - task.tf) > 1e-12 * task.tf) {
    throw InvalidArgument("warm start does not match the task (size or tf)");
  }
  return SolveFrom(robot_, options_, task, &warm_start);
}

}  // namespace ecotraj::ocp
