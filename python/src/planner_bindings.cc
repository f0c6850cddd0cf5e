// ecotraj.Planner and ecotraj.PlanResult: the real-time planner (learning/planner/planner.h) as
// the command line's `plan` calls it (experiments/cli/plan_command.cc), with the joint-limit
// check (plan_limits.h). A Planner keeps one learning::Planner per output rate and a pool of
// workspaces for each, so Python threads plan in parallel (the GIL is released) and a call
// allocates only its result.
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <vector>

#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/learning/planner/model_loading.h"
#include "ecotraj/learning/planner/plan_limits.h"
#include "ecotraj/ocp/limits.h"
#include "ecotraj/python/src/bindings.h"
#include "ecotraj/python/src/model.h"

namespace ecotraj::python {
namespace {

using RobotPtr = std::shared_ptr<const dynamics::Robot>;

// The planner at one output rate, with its free workspaces.
class Core {
 public:
  Core(RobotPtr robot, const learning::AnyModel& model, const learning::PlannerOptions& options)
      : robot_(std::move(robot)), planner_(learning::MakePlanner(robot_->model, model, options)) {
    for (int c = 0; c < planner_.num_candidates(); ++c) {
      names_.push_back(planner_.CandidateName(c));
    }
  }
  const learning::Planner& planner() const { return planner_; }
  const RobotPtr& robot() const { return robot_; }
  const std::vector<std::string>& names() const { return names_; }

  std::unique_ptr<learning::PlannerWorkspace> Acquire() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!free_.empty()) {
        std::unique_ptr<learning::PlannerWorkspace> ws = std::move(free_.back());
        free_.pop_back();
        return ws;
      }
    }
    return std::make_unique<learning::PlannerWorkspace>(planner_);
  }
  void Release(std::unique_ptr<learning::PlannerWorkspace> ws) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(ws));
  }

 private:
  RobotPtr robot_;
  learning::Planner planner_;
  std::vector<std::string> names_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<learning::PlannerWorkspace>> free_;
};

// A workspace borrowed from a core for one scope.
class Borrowed {
 public:
  explicit Borrowed(Core* core) : core_(core), ws_(core->Acquire()) {}
  ~Borrowed() { core_->Release(std::move(ws_)); }
  learning::PlannerWorkspace* get() { return ws_.get(); }

 private:
  Core* core_;
  std::unique_ptr<learning::PlannerWorkspace> ws_;
};

struct Planner {
  RobotPtr robot;
  std::shared_ptr<Model> model;
  learning::PlannerOptions options;  // output_rate_hz set per core
  std::optional<bool> matches;
  std::string differs;

  std::shared_ptr<Core> CoreFor(double rate_hz) {
    std::lock_guard<std::mutex> lock(mutex);
    std::shared_ptr<Core>& core = cores[rate_hz];
    if (!core) {
      learning::PlannerOptions o = options;
      o.output_rate_hz = rate_hz;
      core = std::make_shared<Core>(robot, model->any, o);
    }
    return core;
  }

  std::mutex mutex;
  std::map<double, std::shared_ptr<Core>> cores;
};

const char* StatusName(learning::PlanStatus status) {
  switch (status) {
    case learning::PlanStatus::kOk:
      return "ok";
    case learning::PlanStatus::kInvalidTask:
      return "invalid_task";
    case learning::PlanStatus::kNumericalFailure:
      return "numerical_failure";
    case learning::PlanStatus::kWrongWorkspace:
      return "wrong_workspace";
    case learning::PlanStatus::kLimitsViolated:
      return "limits_violated";
  }
  return "unknown";
}

struct PlanResult {
  std::shared_ptr<Core> core;
  ocp::Task task;
  learning::PlanStatus status = learning::PlanStatus::kInvalidTask;
  std::string message;
  int best = -1, returned = -1;
  double energy_j = 0, prior_energy_j = 0, saving = 0, uncertainty = 0, boundary_error = 0,
         plan_time_s = 0, candidate_energy_j = 0, unpolished_energy_j = 0, mean_energy_j = 0;
  Eigen::VectorXd energies;
  std::optional<ocp::LimitsReport> limits;
  std::shared_ptr<SampledTrajectory> trajectory;
};

double Rate(const py::object& rate_hz) {
  if (rate_hz.is_none()) return 0.0;
  const double r = rate_hz.cast<double>();
  if (r == 0.0) return 0.0;
  if (!(r > 0.0) || !std::isfinite(r)) {
    throw py::value_error("rate_hz must be a finite rate > 0 Hz (or 0 / None: no output)");
  }
  return r;
}

std::shared_ptr<PlanResult> Plan(Planner& p, const py::object& q0, const py::object& qf, double tf,
                                 const py::object& rate_hz, bool limits) {
  auto out = std::make_shared<PlanResult>();
  out->task.q0 = ToVector(q0, "q0");
  out->task.qf = ToVector(qf, "qf");
  out->task.tf = tf;
  out->core = p.CoreFor(Rate(rate_hz));
  {
    py::gil_scoped_release release;
    Core& core = *out->core;
    const learning::Planner& planner = core.planner();
    Borrowed ws(&core);
    out->status = planner.Plan(out->task, ws.get());
    if (out->status == learning::PlanStatus::kInvalidTask) {
      out->message = planner.DescribeInvalidTask(out->task);
    } else if (out->status == learning::PlanStatus::kOk) {
      if (limits && ocp::HasLimits(planner.model())) {
        out->status = learning::CheckPlanLimits(planner, ws.get());
        out->limits = ws.get()->result.limits;
      }
      const learning::PlanResult& r = ws.get()->result;
      out->best = r.best;
      out->returned = r.returned;
      out->energy_j = r.energy_j;
      out->prior_energy_j = r.prior_energy_j;
      out->saving = r.saving;
      out->uncertainty = r.uncertainty;
      out->boundary_error = r.boundary_error;
      out->plan_time_s = r.plan_time_s;
      out->candidate_energy_j = r.candidate_energy_j;
      out->unpolished_energy_j = r.unpolished_energy_j;
      out->mean_energy_j = r.mean_energy_j;
      out->energies = r.energies;
      if (r.points > 0) {
        auto s = std::make_shared<SampledTrajectory>();
        s->robot = core.robot();
        s->t = r.t.head(r.points);
        s->q = r.q.leftCols(r.points).transpose();
        s->v = r.v.leftCols(r.points).transpose();
        s->a = r.a.leftCols(r.points).transpose();
        out->trajectory = std::move(s);
      }
      if (out->status == learning::PlanStatus::kLimitsViolated) {
        out->message = "the plan exceeds the robot's limits";
      }
    } else {
      out->message = std::string("planning failed: ") + learning::ToString(out->status);
    }
  }
  return out;
}

}  // namespace

void RegisterPlanner(py::module_& m) {
  using R = PlanResult;
  py::class_<R, std::shared_ptr<R>>(
      m, "PlanResult",
      "What Planner.plan returns. status \"ok\" or \"limits_violated\" hold a plan; "
      "\"invalid_task\" (message says why), \"numerical_failure\" do not (energies 0, "
      "trajectory None). Energies are the planner's score, J.")
      .def_property_readonly(
          "status", [](const R& r) { return std::string(StatusName(r.status)); },
          "\"ok\", \"limits_violated\" (the returned trajectory exceeds a joint limit: not to "
          "send to the robot), \"invalid_task\" or \"numerical_failure\".")
      .def_property_readonly(
          "ok", [](const R& r) { return r.status == learning::PlanStatus::kOk; },
          "status == \"ok\".")
      .def_property_readonly(
          "message", [](const R& r) { return r.message; },
          "Why the status is not \"ok\" (e.g. the invalid task's problem); \"\" when ok.")
      .def_property_readonly(
          "energy_j", [](const R& r) { return r.energy_j; }, "Score of the returned trajectory, J.")
      .def_property_readonly(
          "prior_energy_j", [](const R& r) { return r.prior_energy_j; },
          "Score of the cubic prior, J.")
      .def_property_readonly(
          "saving", [](const R& r) { return r.saving; },
          "(prior_energy_j - energy_j) / |prior_energy_j|.")
      .def_property_readonly(
          "uncertainty", [](const R& r) { return r.uncertainty; },
          "RMS of the regressor's standard deviation over the score nodes and joints, rad.")
      .def_property_readonly(
          "boundary_error", [](const R& r) { return r.boundary_error; },
          "max of |q(0) - q0|, |q(tf) - qf|, |v(0)|, |v(tf)| of the returned trajectory.")
      .def_property_readonly(
          "plan_time_s", [](const R& r) { return r.plan_time_s; },
          "Wall time of the C++ Plan call, s (without the limit check).")
      .def_property_readonly(
          "candidate_energy_j", [](const R& r) { return r.candidate_energy_j; },
          "Score of the best candidate (the paper's planner), J.")
      .def_property_readonly(
          "unpolished_energy_j", [](const R& r) { return r.unpolished_energy_j; },
          "The best candidate's score on the rule of energy_j (the polish's), J; energy_j is "
          "no higher.")
      .def_property_readonly(
          "mean_energy_j", [](const R& r) { return r.mean_energy_j; },
          "Score of the mean prediction (candidate 0), J.")
      .def_property_readonly(
          "best",
          [](const R& r) -> py::object {
            if (!learning::HoldsPlan(r.status)) return py::none();
            learning::PlanResult tmp;
            tmp.best = r.best;
            tmp.returned = r.returned;
            return py::str(r.core->planner().ReturnedName(tmp));
          },
          "The name of what was returned (\"mean\", \"member 3\", \"polished sample 7\"), None "
          "without a plan.")
      .def_property_readonly(
          "candidates",
          [](const R& r) {
            py::list l;
            for (Eigen::Index c = 0; c < r.energies.size(); ++c) {
              py::dict d;
              d["name"] = r.core->names()[c];
              d["energy_j"] = r.energies(c);
              l.append(d);
            }
            return l;
          },
          "Every candidate as a dict of name and energy_j (score, J), as `ecotraj plan --json`.")
      .def_property_readonly(
          "limits",
          [](const R& r) -> py::object {
            if (!r.limits) return py::none();
            return LimitsDict(*r.limits);
          },
          "The dense joint-limit check of the returned trajectory as a dict (as "
          "Solution.limits), None when not checked (limits=False, no plan, or no limits).")
      .def_property_readonly(
          "trajectory",
          [](const R& r) -> py::object {
            if (!r.trajectory) return py::none();
            return py::cast(r.trajectory);
          },
          "The returned trajectory at the plan's rate_hz (the planner's output: quintic Hermite "
          "interpolation of the prediction, exact at both ends), a Trajectory; None without a "
          "plan or for rate_hz None / 0.")
      .def(
          "sample",
          [](const R& r, double rate_hz, const py::object& t) {
            if (!learning::HoldsPlan(r.status)) {
              throw py::value_error(std::string("the plan has no trajectory (status ") +
                                    StatusName(r.status) + ")");
            }
            const Eigen::VectorXd times = RequestedTimes(r.task.tf, rate_hz, t);
            std::shared_ptr<SampledTrajectory> s;
            {
              py::gil_scoped_release release;
              const learning::Planner& planner = r.core->planner();
              learning::PlannerWorkspace ws(planner);
              planner.Plan(r.task, &ws);  // the same plan again: a planner is deterministic
              const std::unique_ptr<ocp::Trajectory> traj =
                  learning::CandidateTrajectory(planner, &ws, r.returned);
              s = Sample(r.core->robot(), *traj, times);
            }
            return s;
          },
          py::arg("rate_hz") = 100.0, py::arg("t") = py::none(),
          "The returned trajectory with the regressor evaluated at every sample (no "
          "interpolation), at rate_hz from 0 to tf or at the times t: the samples of `ecotraj "
          "plan --out`. Not real-time (plans again and allocates).")
      .def("__repr__", [](const R& r) {
        return std::string("<ecotraj.PlanResult ") + StatusName(r.status) + ", " +
               std::to_string(r.energy_j) + " J>";
      });

  const learning::PlannerOptions kDefaults;  // the keyword defaults of Planner.load
  py::class_<Planner, std::shared_ptr<Planner>>(
      m, "Planner",
      "The real-time planner of a trained model (Planner.load). Immutable and shareable: "
      "threads may call plan at once (the GIL is released).")
      .def_static(
          "load",
          [](const py::object& model_arg, const py::object& robot_arg, const std::string& actuators,
             int samples, unsigned seed, int score_intervals, int polish_iterations,
             int polish_intervals, int polish_basis, bool polish_candidates,
             bool polish_relinearize, bool float32, double max_duration_s) {
            auto p = std::make_shared<Planner>();
            if (py::isinstance<Model>(model_arg)) {
              p->model = model_arg.cast<std::shared_ptr<Model>>();
            } else {
              const std::string path =
                  py::module_::import("os").attr("fspath")(model_arg).cast<std::string>();
              p->model = std::make_shared<Model>();
              RethrowMissing(path, [&] { p->model->any = learning::LoadAnyModel(path); });
            }
            if (robot_arg.is_none() || py::isinstance<py::str>(robot_arg)) {
              const std::string name =
                  robot_arg.is_none() ? p->model->any.robot() : robot_arg.cast<std::string>();
              const bool path =
                  name.find('/') != std::string::npos || name.find(".urdf") != std::string::npos;
              RethrowMissing(path ? name : "", [&] {
                p->robot = std::make_shared<dynamics::Robot>(dynamics::LoadRobot(name, actuators));
              });
            } else {
              p->robot = robot_arg.cast<std::shared_ptr<dynamics::Robot>>();
            }
            p->options.samples = samples;
            p->options.seed = seed;
            p->options.score_intervals = score_intervals;
            p->options.polish_iterations = polish_iterations;
            p->options.polish_intervals = polish_intervals;
            p->options.polish_basis = polish_basis;
            p->options.polish_candidates = polish_candidates;
            p->options.polish_relinearize = polish_relinearize;
            p->options.float32 = float32;
            p->options.max_duration_s = max_duration_s;
            p->CoreFor(100.0);  // refuses bad options and a model of another robot now
            p->matches = learning::RobotMatchesModel(p->model->any, *p->robot, &p->differs);
            if (p->matches == false) {
              Warn("the robot " + p->robot->name + " is not the one the model was trained for: " +
                   p->differs + "; the plan may be far from optimal");
            }
            return p;
          },
          py::arg("model"), py::arg("robot") = py::none(), py::arg("actuators") = "", py::kw_only(),
          py::arg("samples") = kDefaults.samples, py::arg("seed") = kDefaults.seed,
          py::arg("score_intervals") = kDefaults.score_intervals,
          py::arg("polish_iterations") = kDefaults.polish_iterations,
          py::arg("polish_intervals") = kDefaults.polish_intervals,
          py::arg("polish_basis") = kDefaults.polish_basis,
          py::arg("polish_candidates") = kDefaults.polish_candidates,
          py::arg("polish_relinearize") = kDefaults.polish_relinearize,
          py::arg("float32") = kDefaults.float32,
          py::arg("max_duration_s") = kDefaults.max_duration_s,
          "The planner of a model file (path) or a Model, for `robot` (a Robot, a name or URDF "
          "path; default: the model's robot), with the options of `ecotraj plan` (samples, "
          "seed: GP posterior samples; score_intervals, polish_iterations, polish_intervals, "
          "polish_basis, polish_candidates, polish_relinearize, float32) and max_duration_s, the "
          "longest task planned with an output "
          "trajectory. Raises ecotraj.Error (a ValueError) for a malformed model file, a model "
          "trained for another robot or joint count, or bad options, and FileNotFoundError for "
          "a missing file, each with the library's message; warns when the robot's files "
          "differ from the training data's.")
      .def(
          "plan",
          [](Planner& p, const py::object& q0, const py::object& qf, double tf,
             const py::object& rate_hz,
             bool limits) { return Plan(p, q0, qf, tf, rate_hz, limits); },
          py::arg("q0"), py::arg("qf"), py::arg("tf"), py::arg("rate_hz") = 100.0,
          py::arg("limits") = true,
          "Plans the task q0 -> qf (rad, (n,)) in tf seconds; the returned trajectory is "
          "sampled at rate_hz (None or 0: none). With limits=True (as `ecotraj plan`) the "
          "trajectory is checked densely against the joint limits (status "
          "\"limits_violated\" when exceeded; about a millisecond, outside the real-time "
          "path). The real-time path: a task the planner refuses (wrong length, NaN, tf <= 0, "
          "a joint outside its limits, tf > max_duration_s) does not raise but returns a "
          "PlanResult with status \"invalid_task\" and a message; only arguments that are not "
          "1-D arrays of numbers, or a bad rate_hz, raise ValueError. Releases the GIL.")
      .def(
          "_time_cpp_plan",
          [](Planner& p, const py::object& q0, const py::object& qf, double tf,
             const py::object& rate_hz, int repeat) {
            if (repeat < 1) throw py::value_error("repeat must be >= 1");
            const ocp::Task task{ToVector(q0, "q0"), ToVector(qf, "qf"), tf};
            const std::shared_ptr<Core> core = p.CoreFor(Rate(rate_hz));
            Eigen::VectorXd times(repeat);
            {
              py::gil_scoped_release release;
              Borrowed ws(core.get());
              for (int k = 0; k < repeat; ++k) {
                const auto start = std::chrono::steady_clock::now();
                core->planner().Plan(task, ws.get());
                times(k) =
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
              }
            }
            return times;
          },
          py::arg("q0"), py::arg("qf"), py::arg("tf"), py::arg("rate_hz") = 100.0,
          py::arg("repeat") = 1000,
          "Benchmark helper: the wall time (s) of each of `repeat` C++ Planner::Plan calls on "
          "one workspace, as plan(..., limits=False) makes them.")
      .def_property_readonly(
          "robot",
          [](const Planner& p) { return std::const_pointer_cast<dynamics::Robot>(p.robot); },
          "The Robot planned for.")
      .def_property_readonly(
          "model", [](const Planner& p) { return p.model; }, "The Model.")
      .def_property_readonly(
          "robot_matches_model",
          [](const Planner& p) -> py::object {
            if (!p.matches) return py::none();
            return py::bool_(*p.matches);
          },
          "Whether the robot's URDF and actuator files are the training data's; None when "
          "unknown.")
      .def_property_readonly(
          "candidate_names", [](Planner& p) { return p.CoreFor(100.0)->names(); },
          "The candidates' names (\"mean\", \"member 1\", ..., \"sample 1\", ...).")
      .def_property_readonly(
          "residual", [](Planner& p) { return p.CoreFor(100.0)->planner().residual(); },
          "False for the naive (ablation) models, which do not keep the boundary conditions.")
      .def("__repr__", [](const Planner& p) {
        return "<ecotraj.Planner " + p.model->any.kind + " for the " + p.robot->name + ">";
      });
}

}  // namespace ecotraj::python
