#include "ecotraj/ocp/verifier.h"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/rnea.h"

namespace ecotraj::ocp {

static_assert(std::is_same_v<realtype, double>, "SUNDIALS must be built in double precision");

bool VerificationOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (!(std::isfinite(relative_tolerance) && relative_tolerance > 0.0)) {
    return fail("VerificationOptions.relative_tolerance = " + std::to_string(relative_tolerance) +
                " must be finite and > 0");
  }
  if (!(std::isfinite(absolute_tolerance) && absolute_tolerance > 0.0)) {
    return fail("VerificationOptions.absolute_tolerance = " + std::to_string(absolute_tolerance) +
                " must be finite and > 0");
  }
  if (deviation_samples < 1) {
    return fail("VerificationOptions.deviation_samples = " + std::to_string(deviation_samples) +
                " must be >= 1");
  }
  if (max_steps < 1) {
    return fail("VerificationOptions.max_steps = " + std::to_string(max_steps) + " must be >= 1");
  }
  return true;
}

namespace {

// ---- RAII owners of the SUNDIALS objects. Declared in construction order so that destruction
// (reverse order) frees the integrator before the objects it references, and the context last.

struct ContextDeleter {
  void operator()(SUNContext ctx) const { SUNContext_Free(&ctx); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct LinearSolverDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct CvodeDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};

using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinearSolverPtr =
    std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;
using CvodePtr = std::unique_ptr<void, CvodeDeleter>;

std::string FormatDouble(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return buf;
}

// Everything the right-hand sides need, built once per verification: the KDL solvers and every
// buffer, so that no RHS evaluation allocates.
class Simulation {
 public:
  Simulation(const dynamics::Robot& robot, const Trajectory& planned)
      : model_(robot.model),
        planned_(planned),
        n_(robot.model.nv()),
        tf_(planned.tf()),
        data_(robot.model),
        chain_(*robot.kdl_chain),
        dyn_param_(chain_, KDL::Vector(robot.model.gravity(0), robot.model.gravity(1),
                                       robot.model.gravity(2))),
        id_solver_(chain_, KDL::Vector(robot.model.gravity(0), robot.model.gravity(1),
                                       robot.model.gravity(2))),
        no_wrenches_(robot.kdl_chain->getNrOfSegments(), KDL::Wrench::Zero()),
        kdl_q_(n_),
        kdl_v_(n_),
        kdl_zero_(n_),
        kdl_bias_(n_),
        kdl_mass_(n_),
        q_plan_(Eigen::VectorXd::Zero(n_)),
        v_plan_(Eigen::VectorXd::Zero(n_)),
        a_plan_(Eigen::VectorXd::Zero(n_)),
        u_(Eigen::VectorXd::Zero(n_)),
        rhs_(Eigen::VectorXd::Zero(n_)),
        mass_(Eigen::MatrixXd::Zero(n_, n_)),
        ldlt_(n_) {
    KDL::SetToZero(kdl_zero_);
    for (int i = 0; i < n_; ++i)
      reflected_inertia_.push_back(model_.actuators[i].reflected_inertia);
  }

  int n() const { return n_; }
  const std::string& error() const { return error_; }

  /// The planned trajectory at t (clamped to [0, tf]) into q_plan_, v_plan_, a_plan_.
  void EvaluatePlan(double t) {
    planned_.Evaluate(std::clamp(t, 0.0, tf_), q_plan_, v_plan_, a_plan_);
  }
  const Eigen::VectorXd& q_plan() const { return q_plan_; }
  const Eigen::VectorXd& v_plan() const { return v_plan_; }

  /// x' = (v, M^-1 (u - bias - friction)). Returns 0, > 0 (recoverable) or < 0 (fatal).
  int StateRhs(double t, const double* x, double* xdot) {
    const int flag = UpdateControl(t);
    if (flag != 0) return flag;
    Eigen::Map<const Eigen::VectorXd> q(x, n_), v(x + n_, n_);
    Eigen::Map<Eigen::VectorXd> qdot(xdot, n_), vdot(xdot + n_, n_);
    if (!q.allFinite() || !v.allFinite()) return 1;
    kdl_q_.data = q;
    kdl_v_.data = v;
    const int mass_flag = dyn_param_.JntToMass(kdl_q_, kdl_mass_);
    if (mass_flag < 0)
      return Fail("KDL::ChainDynParam::JntToMass failed with " + std::to_string(mass_flag));
    const int id_flag = id_solver_.CartToJnt(kdl_q_, kdl_v_, kdl_zero_, no_wrenches_, kdl_bias_);
    if (id_flag < 0)
      return Fail("KDL::ChainIdSolver_RNE::CartToJnt failed with " + std::to_string(id_flag));
    mass_ = kdl_mass_.data;
    for (int i = 0; i < n_; ++i) {
      mass_(i, i) += reflected_inertia_[i];
      rhs_(i) = u_(i) - kdl_bias_(i) - model_.actuators[i].FrictionTorque(v(i));
    }
    ldlt_.compute(mass_);
    if (ldlt_.info() != Eigen::Success) return 1;
    qdot = v;
    vdot = ldlt_.solve(rhs_);
    if (!vdot.allFinite()) return 1;
    return 0;
  }

  /// Energy integrand sum_i r_i u_i^2 + v_sim,i u_i.
  int QuadratureRhs(double t, const double* x, double* power) {
    const int flag = UpdateControl(t);
    if (flag != 0) return flag;
    double p = 0.0;
    for (int i = 0; i < n_; ++i) p += model_.actuators[i].r * u_(i) * u_(i) + x[n_ + i] * u_(i);
    if (!std::isfinite(p)) return 1;
    *power = p;
    return 0;
  }

  /// Exceptions escaping an RHS are recorded here and turned into a fatal flag.
  int Fail(const std::string& what) {
    if (error_.empty()) error_ = what;
    return -1;
  }

 private:
  /// u(t) = RNEA(q_plan(t), v_plan(t), a_plan(t)) incl. friction; cached by t (u does not depend
  /// on the state, and the quadrature RHS is usually called at the state RHS's last time).
  int UpdateControl(double t) {
    if (have_control_ && t == control_time_) return 0;
    have_control_ = false;
    EvaluatePlan(t);
    dynamics::Rnea(model_, data_, q_plan_, v_plan_, a_plan_);
    u_ = data_.tau;
    if (!u_.allFinite()) return 1;
    have_control_ = true;
    control_time_ = t;
    return 0;
  }

  const dynamics::Model& model_;
  const Trajectory& planned_;
  const int n_;
  const double tf_;
  dynamics::Data data_;
  // A private copy: KDL::Joint caches its last pose in mutable members, so solvers of several
  // threads must not share one chain.
  KDL::Chain chain_;
  KDL::ChainDynParam dyn_param_;
  KDL::ChainIdSolver_RNE id_solver_;
  const KDL::Wrenches no_wrenches_;
  KDL::JntArray kdl_q_, kdl_v_, kdl_zero_, kdl_bias_;
  KDL::JntSpaceInertiaMatrix kdl_mass_;
  std::vector<double> reflected_inertia_;
  Eigen::VectorXd q_plan_, v_plan_, a_plan_;
  Eigen::VectorXd u_;
  Eigen::VectorXd rhs_;
  Eigen::MatrixXd mass_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
  bool have_control_ = false;
  double control_time_ = 0.0;
  std::string error_;
};

int StateRhsCallback(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* sim = static_cast<Simulation*>(user_data);
  try {
    return sim->StateRhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  } catch (const std::exception& e) {
    return sim->Fail(std::string("exception in the dynamics right-hand side: ") + e.what());
  } catch (...) {
    return sim->Fail("unknown exception in the dynamics right-hand side");
  }
}

int QuadratureRhsCallback(realtype t, N_Vector y, N_Vector yq_dot, void* user_data) {
  auto* sim = static_cast<Simulation*>(user_data);
  try {
    return sim->QuadratureRhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(yq_dot));
  } catch (const std::exception& e) {
    return sim->Fail(std::string("exception in the energy right-hand side: ") + e.what());
  } catch (...) {
    return sim->Fail("unknown exception in the energy right-hand side");
  }
}

// Keeps CVODES quiet (no printing to stderr) and remembers its last error message.
void ErrorHandler(int error_code, const char* module, const char* function, char* msg,
                  void* user_data) {
  if (error_code >= 0) return;  // warnings
  try {
    auto* last = static_cast<std::string*>(user_data);
    *last = std::string(module ? module : "CVODES") + "/" + (function ? function : "?") + ": " +
            (msg ? msg : "");
  } catch (...) {
  }
}

std::string FlagName(int flag) {
  // CVodeGetReturnFlagName returns a malloc'ed string.
  char* name = CVodeGetReturnFlagName(flag);
  std::string out = name ? name : ("flag " + std::to_string(flag));
  free(name);
  return out;
}

}  // namespace

Verification VerifyBySimulation(const dynamics::Robot& robot, const Trajectory& planned,
                                const VerificationOptions& options) {
  const int n = robot.model.nv();
  if (planned.nv() != n) {
    throw InvalidArgument("VerifyBySimulation: planned.nv() = " + std::to_string(planned.nv()) +
                          " but the robot's model.nv() = " + std::to_string(n));
  }
  if (!robot.kdl_chain) {
    throw InvalidArgument(
        "VerifyBySimulation: the robot has no KDL chain (load it with LoadRobot)");
  }
  if (static_cast<int>(robot.kdl_chain->getNrOfJoints()) != n) {
    throw InvalidArgument("VerifyBySimulation: robot.kdl_chain has " +
                          std::to_string(robot.kdl_chain->getNrOfJoints()) +
                          " joints but model.nv() = " + std::to_string(n));
  }
  if (static_cast<int>(robot.model.actuators.size()) != n) {
    throw InvalidArgument("VerifyBySimulation: model.actuators has " +
                          std::to_string(robot.model.actuators.size()) +
                          " entries but model.nv() = " + std::to_string(n));
  }
  std::string error;
  if (!options.IsValid(&error)) throw InvalidArgument("VerifyBySimulation: " + error);
  const double tf = planned.tf();
  if (!(std::isfinite(tf) && tf > 0.0)) {
    throw InvalidArgument("VerifyBySimulation: planned.tf() = " + FormatDouble(tf) +
                          " must be finite and > 0");
  }

  Verification result;
  Simulation sim(robot, planned);
  std::string cvodes_error;
  double t_reached = 0.0;

  auto failure = [&](const std::string& what, int flag) {
    result.integrated = false;
    result.message = what + " returned " + FlagName(flag) + " at t = " + FormatDouble(t_reached) +
                     " s (tf = " + FormatDouble(tf) + " s)";
    if (!sim.error().empty()) result.message += "; " + sim.error();
    if (!cvodes_error.empty()) result.message += "; " + cvodes_error;
    // tf was not reached: nothing about the end of the motion is known.
    result.terminal_position_error = std::numeric_limits<double>::infinity();
    result.terminal_velocity_error = std::numeric_limits<double>::infinity();
    result.energy_j = std::numeric_limits<double>::quiet_NaN();
    return result;
  };
  auto setup_failure = [&](const std::string& what) {
    result.integrated = false;
    result.message = "CVODES setup failed: " + what;
    result.terminal_position_error = std::numeric_limits<double>::infinity();
    result.terminal_velocity_error = std::numeric_limits<double>::infinity();
    result.energy_j = std::numeric_limits<double>::quiet_NaN();
    return result;
  };

  SUNContext raw_ctx = nullptr;
  if (SUNContext_Create(nullptr, &raw_ctx) != 0 || raw_ctx == nullptr) {
    return setup_failure("SUNContext_Create");
  }
  const ContextPtr ctx(raw_ctx);
  const VectorPtr y(N_VNew_Serial(2 * n, ctx.get()));
  const VectorPtr yq(N_VNew_Serial(1, ctx.get()));
  if (!y || !yq) return setup_failure("N_VNew_Serial");
  const MatrixPtr jac(SUNDenseMatrix(2 * n, 2 * n, ctx.get()));
  if (!jac) return setup_failure("SUNDenseMatrix");
  const LinearSolverPtr linear_solver(SUNLinSol_Dense(y.get(), jac.get(), ctx.get()));
  if (!linear_solver) return setup_failure("SUNLinSol_Dense");
  const CvodePtr mem(CVodeCreate(CV_BDF, ctx.get()));
  if (!mem) return setup_failure("CVodeCreate");
  CVodeSetErrHandlerFn(mem.get(), ErrorHandler, &cvodes_error);

  // x(0) = (q_plan(0), 0): the motion starts at rest where the plan starts.
  double* x = N_VGetArrayPointer(y.get());
  sim.EvaluatePlan(0.0);
  for (int i = 0; i < n; ++i) {
    x[i] = sim.q_plan()(i);
    x[n + i] = 0.0;
  }
  N_VGetArrayPointer(yq.get())[0] = 0.0;

  int flag = CVodeInit(mem.get(), StateRhsCallback, 0.0, y.get());
  if (flag < 0) return failure("CVodeInit", flag);
  if ((flag = CVodeSetUserData(mem.get(), &sim)) < 0) return failure("CVodeSetUserData", flag);
  flag = CVodeSStolerances(mem.get(), options.relative_tolerance, options.absolute_tolerance);
  if (flag < 0) return failure("CVodeSStolerances", flag);
  flag = CVodeSetLinearSolver(mem.get(), linear_solver.get(), jac.get());
  if (flag < 0) return failure("CVodeSetLinearSolver", flag);
  if ((flag = CVodeQuadInit(mem.get(), QuadratureRhsCallback, yq.get())) < 0) {
    return failure("CVodeQuadInit", flag);
  }
  flag = CVodeQuadSStolerances(mem.get(), options.relative_tolerance, options.absolute_tolerance);
  if (flag < 0) return failure("CVodeQuadSStolerances", flag);
  if ((flag = CVodeSetQuadErrCon(mem.get(), SUNTRUE)) < 0) {
    return failure("CVodeSetQuadErrCon", flag);
  }
  if ((flag = CVodeSetStopTime(mem.get(), tf)) < 0) return failure("CVodeSetStopTime", flag);

  const int samples = options.deviation_samples;
  for (int k = 1; k <= samples; ++k) {
    const double t_out = (k == samples) ? tf : tf * static_cast<double>(k) / samples;
    // max_steps is a budget for the whole horizon; CVodeSetMaxNumSteps counts per CVode call.
    long steps = 0;
    CVodeGetNumSteps(mem.get(), &steps);
    result.steps = steps;
    const long remaining = options.max_steps - steps;
    if (remaining < 1) return failure("CVode (step budget max_steps exhausted)", CV_TOO_MUCH_WORK);
    if ((flag = CVodeSetMaxNumSteps(mem.get(), remaining)) < 0) {
      return failure("CVodeSetMaxNumSteps", flag);
    }
    double t_ret = t_reached;
    flag = CVode(mem.get(), t_out, y.get(), &t_ret, CV_NORMAL);
    CVodeGetNumSteps(mem.get(), &steps);
    result.steps = steps;
    t_reached = t_ret;
    if (flag < 0) return failure("CVode", flag);

    sim.EvaluatePlan(t_out);
    for (int i = 0; i < n; ++i) {
      const double dev = std::abs(x[i] - sim.q_plan()(i));
      result.max_deviation = std::max(
          result.max_deviation, std::isnan(dev) ? std::numeric_limits<double>::infinity() : dev);
    }
  }

  // At tf: terminal errors against the plan (q_plan_ / v_plan_ hold the plan at tf).
  for (int i = 0; i < n; ++i) {
    result.terminal_position_error =
        std::max(result.terminal_position_error, std::abs(x[i] - sim.q_plan()(i)));
    result.terminal_velocity_error =
        std::max(result.terminal_velocity_error, std::abs(x[n + i] - sim.v_plan()(i)));
  }
  double t_quad = 0.0;
  if ((flag = CVodeGetQuad(mem.get(), &t_quad, yq.get())) < 0) {
    return failure("CVodeGetQuad", flag);
  }
  result.energy_j = N_VGetArrayPointer(yq.get())[0];

  bool finite = std::isfinite(result.energy_j);
  for (int i = 0; i < 2 * n; ++i) finite = finite && std::isfinite(x[i]);
  if (!finite) {
    result.integrated = false;
    result.message =
        "the simulated state or energy at tf = " + FormatDouble(tf) + " s is not finite";
    return result;
  }
  result.integrated = true;
  return result;
}

}  // namespace ecotraj::ocp
