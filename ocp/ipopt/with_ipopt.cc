// IPOPT (coinor-libipopt, MUMPS) on the transcription: a TNLP that forwards every callback to
// Transcription, and the mapping of IPOPT's return codes to SolveStatus.
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <chrono>
#include <sstream>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/ipopt/backend.h"

namespace ecotraj::ocp::ipopt_detail {
namespace {

using Ipopt::Index;
using Ipopt::Number;

class CollocationTnlp : public Ipopt::TNLP {
 public:
  CollocationTnlp(Transcription& nlp, const std::vector<double>& x0, bool exact_hessian,
                  double max_seconds, BackendResult* result)
      : nlp_(nlp),
        x0_(x0),
        exact_hessian_(exact_hessian),
        max_seconds_(max_seconds),
        result_(result),
        start_(std::chrono::steady_clock::now()) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = nlp_.num_variables();
    m = nlp_.num_constraints();
    nnz_jac_g = static_cast<Index>(nlp_.jacobian_rows().size());
    nnz_h_lag = exact_hessian_ ? static_cast<Index>(nlp_.hessian_rows().size()) : 0;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    nlp_.Bounds(x_l, x_u, g_l, g_u);
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (init_z || init_lambda) return false;  // only a primal start is given
    if (init_x) std::copy(x0_.begin(), x0_.begin() + n, x);
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& obj_value) override {
    return nlp_.Objective(x, &obj_value);
  }

  bool eval_grad_f(Index, const Number* x, bool, Number* grad_f) override {
    nlp_.Gradient(x, grad_f);
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    return nlp_.Constraints(x, g);
  }

  bool eval_jac_g(Index, const Number* x, bool, Index, Index nele_jac, Index* i_row, Index* j_col,
                  Number* values) override {
    if (values == nullptr) {
      const std::vector<int>& r = nlp_.jacobian_rows();
      const std::vector<int>& c = nlp_.jacobian_cols();
      std::copy(r.begin(), r.begin() + nele_jac, i_row);
      std::copy(c.begin(), c.begin() + nele_jac, j_col);
      return true;
    }
    return nlp_.JacobianValues(x, values);
  }

  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number* lambda, bool,
              Index nele_hess, Index* i_row, Index* j_col, Number* values) override {
    if (!exact_hessian_) return false;
    if (values == nullptr) {
      const std::vector<int>& r = nlp_.hessian_rows();
      const std::vector<int>& c = nlp_.hessian_cols();
      std::copy(r.begin(), r.begin() + nele_hess, i_row);
      std::copy(c.begin(), c.begin() + nele_hess, j_col);
      return true;
    }
    return nlp_.HessianValues(x, obj_factor, lambda, values);
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number obj_value, Number, Number,
                             Number, Number, Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    if (iter == 0) result_->initial_objective = obj_value;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    return elapsed < max_seconds_;  // false stops IPOPT: User_Requested_Stop
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number obj_value,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    if (x != nullptr) result_->x.assign(x, x + n);
    result_->final_objective = obj_value;
  }

 private:
  Transcription& nlp_;
  const std::vector<double>& x0_;
  bool exact_hessian_;
  double max_seconds_;
  BackendResult* result_;
  std::chrono::steady_clock::time_point start_;
};

const char* Name(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "time limit (max_solver_time_s)";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "unknown IPOPT return code";
}

SolveStatus StatusOf(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return SolveStatus::kConverged;
    case Ipopt::Infeasible_Problem_Detected:
      return SolveStatus::kInfeasible;
    case Ipopt::Solved_To_Acceptable_Level:  // a weaker tolerance only: not the optimum asked for
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded:
    case Ipopt::User_Requested_Stop:  // the wall-time budget (intermediate_callback)
      return SolveStatus::kNoConvergence;
    default:
      return SolveStatus::kFailed;
  }
}

}  // namespace

bool BackendAvailable() { return true; }

std::string BackendVersion() { return IPOPT_VERSION; }

BackendResult RunIpopt(Transcription& nlp, const std::vector<double>& x0,
                       const IpoptOptions& options, bool warm) {
  BackendResult result;
  const bool exact = options.hessian == IpoptOptions::Hessian::kExact;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->RethrowNonIpoptException(false);
  Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();
  o->SetIntegerValue("print_level", options.print_level);
  o->SetStringValue("sb", "yes");  // no banner
  o->SetStringValue("linear_solver", "mumps");
  o->SetStringValue("hessian_approximation", exact ? "exact" : "limited-memory");
  o->SetNumericValue("tol", options.tolerance);
  o->SetNumericValue("constr_viol_tol", options.constraint_tolerance);
  o->SetIntegerValue("max_iter", options.max_iterations);
  if (warm) o->SetNumericValue("mu_init", options.warm_start_mu_init);
  // No options file: the solve is defined by IpoptOptions alone.
  std::istringstream no_file;
  Ipopt::ApplicationReturnStatus status = app->Initialize(no_file);
  if (status != Ipopt::Solve_Succeeded) {
    result.message = std::string("IPOPT initialisation failed: ") + Name(status);
    return result;
  }
  Ipopt::SmartPtr<Ipopt::TNLP> tnlp =
      new CollocationTnlp(nlp, x0, exact, options.max_solver_time_s, &result);
  status = app->OptimizeTNLP(tnlp);
  result.status = StatusOf(status);
  result.message = std::string("IPOPT: ") + Name(status);
  if (Ipopt::IsValid(app->Statistics())) result.iterations = app->Statistics()->IterationCount();
  return result;
}

}  // namespace ecotraj::ocp::ipopt_detail
