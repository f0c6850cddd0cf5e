// Longer than most files: the SUNDIALS objects' owners, the simulation's right-hand sides and
// the replay that the open-loop and windowed checks share belong together; none is used elsewhere.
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
  if (!(std::isfinite(window_s) && window_s > 0.0)) {
    return fail("VerificationOptions.window_s must be finite and > 0");
  }
  for (double tol : {position_tolerance_rad, velocity_tolerance_rad_s, energy_tolerance}) {
    if (!(tol >= 0.0)) return fail("VerificationOptions tolerances must be >= 0");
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

// Runs `rhs` for CVODES; an exception becomes the simulation's failure, naming `what`.
template <typename Rhs>
int Guarded(Simulation* sim, const char* what, Rhs&& rhs) {
  try {
    return rhs();
  } catch (const std::exception& e) {
    return sim->Fail(std::string("exception in the ") + what + ": " + e.what());
  } catch (...) {
    return sim->Fail(std::string("unknown exception in the ") + what);
  }
}

int StateRhsCallback(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* sim = static_cast<Simulation*>(user_data);
  return Guarded(sim, "dynamics right-hand side",
                 [&] { return sim->StateRhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot)); });
}

int QuadratureRhsCallback(realtype t, N_Vector y, N_Vector yq_dot, void* user_data) {
  auto* sim = static_cast<Simulation*>(user_data);
  return Guarded(sim, "energy right-hand side", [&] {
    return sim->QuadratureRhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(yq_dot));
  });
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

namespace {

// One CVODES integrator reused for every replay of a verification (CVodeReInit between them).
class Replayer {
 public:
  Replayer(Simulation* sim, const VerificationOptions& options) : sim_(sim), options_(options) {}

  // The outcome of one replay from t0 (state x0) to t1.
  struct Outcome {
    bool ok = false;
    std::string message;  // why not ok
    double t_reached = 0.0;
    double max_deviation = 0;  // over the samples of [t0, t1]
    double end_position_error = std::numeric_limits<double>::infinity();
    double end_velocity_error = std::numeric_limits<double>::infinity();
    double energy_j = std::numeric_limits<double>::quiet_NaN();
    long steps = 0;
  };

  Outcome Run(double t0, double t1, const Eigen::VectorXd& x0, int samples) {
    Outcome out;
    out.t_reached = t0;
    const int n = sim_->n();
    auto failure = [&](const std::string& what, int flag) {
      out.ok = false;
      out.message = what + " returned " + FlagName(flag) +
                    " at t = " + FormatDouble(out.t_reached) + " s (window ends at " +
                    FormatDouble(t1) + " s)";
      if (!sim_->error().empty()) out.message += "; " + sim_->error();
      if (!cvodes_error_.empty()) out.message += "; " + cvodes_error_;
      out.end_position_error = out.end_velocity_error = std::numeric_limits<double>::infinity();
      out.energy_j = std::numeric_limits<double>::quiet_NaN();
      return out;
    };
    if (!setup_error_.empty() || (!mem_ && !Setup(n))) {
      out.message = "CVODES setup failed: " + setup_error_;
      return out;
    }
    double* x = N_VGetArrayPointer(y_.get());
    for (int i = 0; i < 2 * n; ++i) x[i] = x0(i);
    N_VGetArrayPointer(yq_.get())[0] = 0.0;
    int flag;
    if (!initialised_) {
      if ((flag = CVodeInit(mem_.get(), StateRhsCallback, t0, y_.get())) < 0)
        return failure("CVodeInit", flag);
      if ((flag = CVodeSetUserData(mem_.get(), sim_)) < 0) return failure("CVodeSetUserData", flag);
      flag =
          CVodeSStolerances(mem_.get(), options_.relative_tolerance, options_.absolute_tolerance);
      if (flag < 0) return failure("CVodeSStolerances", flag);
      if ((flag = CVodeSetLinearSolver(mem_.get(), linear_solver_.get(), jac_.get())) < 0)
        return failure("CVodeSetLinearSolver", flag);
      if ((flag = CVodeQuadInit(mem_.get(), QuadratureRhsCallback, yq_.get())) < 0)
        return failure("CVodeQuadInit", flag);
      flag = CVodeQuadSStolerances(mem_.get(), options_.relative_tolerance,
                                   options_.absolute_tolerance);
      if (flag < 0) return failure("CVodeQuadSStolerances", flag);
      if ((flag = CVodeSetQuadErrCon(mem_.get(), SUNTRUE)) < 0)
        return failure("CVodeSetQuadErrCon", flag);
      initialised_ = true;
    } else {
      if ((flag = CVodeReInit(mem_.get(), t0, y_.get())) < 0) return failure("CVodeReInit", flag);
      if ((flag = CVodeQuadReInit(mem_.get(), yq_.get())) < 0)
        return failure("CVodeQuadReInit", flag);
    }
    if ((flag = CVodeSetStopTime(mem_.get(), t1)) < 0) return failure("CVodeSetStopTime", flag);

    for (int k = 1; k <= samples; ++k) {
      const double t_out = (k == samples) ? t1 : t0 + (t1 - t0) * static_cast<double>(k) / samples;
      // max_steps is a budget for the whole replay; CVodeSetMaxNumSteps counts per CVode call.
      long steps = 0;
      CVodeGetNumSteps(mem_.get(), &steps);
      out.steps = steps;
      const long remaining = options_.max_steps - steps;
      if (remaining < 1) {
        return failure("CVode (step budget max_steps exhausted)", CV_TOO_MUCH_WORK);
      }
      if ((flag = CVodeSetMaxNumSteps(mem_.get(), remaining)) < 0)
        return failure("CVodeSetMaxNumSteps", flag);
      double t_ret = out.t_reached;
      flag = CVode(mem_.get(), t_out, y_.get(), &t_ret, CV_NORMAL);
      CVodeGetNumSteps(mem_.get(), &steps);
      out.steps = steps;
      out.t_reached = t_ret;
      if (flag < 0) return failure("CVode", flag);
      sim_->EvaluatePlan(t_out);
      for (int i = 0; i < n; ++i) {
        const double dev = std::abs(x[i] - sim_->q_plan()(i));
        out.max_deviation = std::max(
            out.max_deviation, std::isnan(dev) ? std::numeric_limits<double>::infinity() : dev);
      }
    }
    // At t1: the errors against the plan (q_plan / v_plan hold the plan at t1).
    out.end_position_error = out.end_velocity_error = 0.0;
    for (int i = 0; i < n; ++i) {
      out.end_position_error = std::max(out.end_position_error, std::abs(x[i] - sim_->q_plan()(i)));
      out.end_velocity_error =
          std::max(out.end_velocity_error, std::abs(x[n + i] - sim_->v_plan()(i)));
    }
    double t_quad = 0.0;
    if ((flag = CVodeGetQuad(mem_.get(), &t_quad, yq_.get())) < 0)
      return failure("CVodeGetQuad", flag);
    out.energy_j = N_VGetArrayPointer(yq_.get())[0];
    bool finite = std::isfinite(out.energy_j);
    for (int i = 0; i < 2 * n; ++i) finite = finite && std::isfinite(x[i]);
    if (!finite) {
      out.message = "the simulated state or energy at t = " + FormatDouble(t1) + " s is not finite";
      out.end_position_error = out.end_velocity_error = std::numeric_limits<double>::infinity();
      return out;
    }
    out.ok = true;
    return out;
  }

 private:
  bool Setup(int n) {
    SUNContext raw_ctx = nullptr;
    if (SUNContext_Create(nullptr, &raw_ctx) != 0 || raw_ctx == nullptr) {
      setup_error_ = "SUNContext_Create";
      return false;
    }
    ctx_.reset(raw_ctx);
    y_.reset(N_VNew_Serial(2 * n, ctx_.get()));
    yq_.reset(N_VNew_Serial(1, ctx_.get()));
    if (!y_ || !yq_) return setup_error_ = "N_VNew_Serial", false;
    jac_.reset(SUNDenseMatrix(2 * n, 2 * n, ctx_.get()));
    if (!jac_) return setup_error_ = "SUNDenseMatrix", false;
    linear_solver_.reset(SUNLinSol_Dense(y_.get(), jac_.get(), ctx_.get()));
    if (!linear_solver_) return setup_error_ = "SUNLinSol_Dense", false;
    mem_.reset(CVodeCreate(CV_BDF, ctx_.get()));
    if (!mem_) return setup_error_ = "CVodeCreate", false;
    CVodeSetErrHandlerFn(mem_.get(), ErrorHandler, &cvodes_error_);
    return true;
  }

  Simulation* sim_;
  const VerificationOptions& options_;
  std::string setup_error_, cvodes_error_;
  bool initialised_ = false;
  // Construction order = the order the SUNDIALS objects reference each other; members are
  // destroyed in reverse, the integrator first and the context last.
  ContextPtr ctx_;
  VectorPtr y_, yq_;
  MatrixPtr jac_;
  LinearSolverPtr linear_solver_;
  CvodePtr mem_;
};

}  // namespace

Verification VerifyBySimulation(const dynamics::Robot& robot, const Trajectory& planned,
                                const VerificationOptions& options, double planned_energy_j) {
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

  Simulation sim(robot, planned);
  Replayer replayer(&sim, options);
  auto planned_state = [&](double t) {
    sim.EvaluatePlan(t);
    Eigen::VectorXd x(2 * n);
    x << sim.q_plan(), sim.v_plan();
    return x;
  };

  // Open loop from x(0) = (q_plan(0), 0): the motion starts at rest where the plan starts.
  Eigen::VectorXd x0 = planned_state(0.0);
  x0.tail(n).setZero();
  const Replayer::Outcome open = replayer.Run(0.0, tf, x0, options.deviation_samples);
  Verification result;
  result.integrated = open.ok;
  result.message = open.message;
  result.terminal_position_error = open.end_position_error;
  result.terminal_velocity_error = open.end_velocity_error;
  result.max_deviation = open.max_deviation;
  result.energy_j = open.energy_j;
  result.steps = open.steps;

  // Windowed: equal windows of at most window_s, each from the planned state at its start.
  const int windows = std::max(1, static_cast<int>(std::ceil(tf / options.window_s - 1e-9)));
  result.windows = windows;
  if (windows == 1) {
    result.window_position_error = open.end_position_error;
    result.window_velocity_error = open.end_velocity_error;
    result.windowed_energy_j = open.energy_j;
    if (!open.ok) result.failure = "the replay failed: " + open.message;
  } else {
    const int samples = std::max(1, options.deviation_samples / windows);
    for (int w = 0; w < windows && result.failure.empty(); ++w) {
      const double t0 = tf * w / windows, t1 = w + 1 == windows ? tf : tf * (w + 1) / windows;
      const Replayer::Outcome o = replayer.Run(t0, t1, planned_state(t0), samples);
      if (!o.ok) {
        result.failure = "window " + std::to_string(w + 1) + " of " + std::to_string(windows) +
                         " failed: " + o.message;
        result.window_position_error = result.window_velocity_error =
            std::numeric_limits<double>::infinity();
        result.windowed_energy_j = std::numeric_limits<double>::quiet_NaN();
        break;
      }
      result.window_position_error = std::max(result.window_position_error, o.end_position_error);
      result.window_velocity_error = std::max(result.window_velocity_error, o.end_velocity_error);
      result.windowed_energy_j += o.energy_j;
    }
  }
  if (result.failure.empty()) {
    if (!(result.window_position_error <= options.position_tolerance_rad)) {
      result.failure = "the replay ends " + FormatDouble(result.window_position_error) +
                       " rad from the plan (tolerance " +
                       FormatDouble(options.position_tolerance_rad) + " rad)";
    } else if (!(result.window_velocity_error <= options.velocity_tolerance_rad_s)) {
      result.failure = "the replay ends " + FormatDouble(result.window_velocity_error) +
                       " rad/s from the plan's velocity (tolerance " +
                       FormatDouble(options.velocity_tolerance_rad_s) + " rad/s)";
    } else if (std::isfinite(planned_energy_j) &&
               !(std::abs(result.windowed_energy_j - planned_energy_j) <=
                 options.energy_tolerance * std::max(1.0, std::abs(planned_energy_j)))) {
      result.failure = "the simulated energy " + FormatDouble(result.windowed_energy_j) +
                       " J differs from the planned " + FormatDouble(planned_energy_j) + " J";
    }
  }
  result.passed = result.failure.empty();
  return result;
}

}  // namespace ecotraj::ocp
