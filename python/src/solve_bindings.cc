// ecotraj.solve and ecotraj.Solution: the oracle (ocp/min_energy_problem.h) as the command
// line's `solve` calls it (experiments/cli/solve_command.cc).
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/python/src/bindings.h"

namespace ecotraj::python {
namespace {

struct Solution {
  std::shared_ptr<const dynamics::Robot> robot;
  ocp::OracleSolution s;
  ocp::Task task;
};

py::dict VerificationDict(const ocp::Verification& ver) {
  py::dict j;
  j["passed"] = ver.passed;
  j["windows"] = ver.windows;
  j["window_position_error"] = ver.window_position_error;
  j["window_velocity_error"] = ver.window_velocity_error;
  j["windowed_energy_j"] = ver.windowed_energy_j;
  j["integrated"] = ver.integrated;
  j["terminal_position_error"] = ver.terminal_position_error;
  j["terminal_velocity_error"] = ver.terminal_velocity_error;
  j["max_deviation"] = ver.max_deviation;
  j["energy_j"] = ver.energy_j;
  if (!ver.passed) j["failure"] = ver.failure;
  if (!ver.integrated) j["message"] = ver.message;
  return j;
}

}  // namespace

/// "on"/"off" or a bool, as the command line's --limits.
bool LimitsSwitch(const py::object& limits) {
  if (py::isinstance<py::bool_>(limits)) return limits.cast<bool>();
  if (py::isinstance<py::str>(limits)) {
    const std::string s = limits.cast<std::string>();
    if (s == "on") return true;
    if (s == "off") return false;
  }
  throw py::value_error("limits must be True, False, \"on\" or \"off\"");
}

void RegisterSolve(py::module_& m) {
  py::class_<Solution, std::shared_ptr<Solution>>(
      m, "Solution",
      "The oracle's minimum-energy trajectory of one task (ecotraj.solve), verified by "
      "simulation. Trust it only when converged is True.")
      .def_property_readonly(
          "status", [](const Solution& x) { return std::string(ocp::ToString(x.s.status)); },
          "\"converged\", \"no_convergence\", \"failed\", \"verification_failed\" or "
          "\"infeasible\" (the limits could not be held).")
      .def_property_readonly(
          "converged", [](const Solution& x) { return x.s.converged(); },
          "True when the solve converged and, with verification on, passed the simulation "
          "check: the only status to trust.")
      .def_property_readonly(
          "message", [](const Solution& x) { return x.s.message; },
          "Ceres' termination message, or why the solve failed.")
      .def_property_readonly(
          "energy_j", [](const Solution& x) { return x.s.energy.energy_j; },
          "Electrical energy of the solution, J (adaptive evaluator, ocp/energy.h).")
      .def_property_readonly(
          "prior_energy_j", [](const Solution& x) { return x.s.prior_energy.energy_j; },
          "Energy of the cubic prior of the same task, J.")
      .def_property_readonly(
          "saving", [](const Solution& x) { return x.s.saving(); },
          "(prior_energy_j - energy_j) / |prior_energy_j| (0 when the prior needs no energy).")
      .def_property_readonly(
          "energy_parts_j",
          [](const Solution& x) {
            py::dict d;
            d["joule"] = x.s.energy.joule_j;
            d["mechanical"] = x.s.energy.mechanical_j;
            d["friction"] = x.s.energy.friction_j;
            return d;
          },
          "The energy's parts, J: dict of joule, mechanical, friction.")
      .def_property_readonly(
          "iterations", [](const Solution& x) { return x.s.iterations; },
          "Levenberg-Marquardt iterations, all solves.")
      .def_property_readonly(
          "solve_time_s", [](const Solution& x) { return x.s.solve_time_s; },
          "Wall time of the solves and limit checks, s.")
      .def_property_readonly(
          "verification",
          [](const Solution& x) -> py::object {
            if (!x.s.verified) return py::none();
            return VerificationDict(x.s.verification);
          },
          "The CVODES re-simulation as a dict (the keys of `ecotraj solve --json`), None when "
          "verification was off.")
      .def_property_readonly(
          "limits",
          [](const Solution& x) -> py::object {
            if (!x.s.limits.checked) return py::none();
            return LimitsDict(x.s.limits);
          },
          "The dense joint-limit check as a dict (feasible, max_torque_ratio, "
          "max_velocity_ratio, max_position_violation_rad, active, samples, screened), None when "
          "limits were off "
          "or the robot has none.")
      .def_property_readonly(
          "tf", [](const Solution& x) { return x.task.tf; }, "The task's duration, s.")
      .def(
          "sample",
          [](const Solution& x, double rate_hz, const py::object& t) {
            if (!x.s.trajectory) throw py::value_error("the solution holds no trajectory");
            return Sample(x.robot, *x.s.trajectory, RequestedTimes(x.task.tf, rate_hz, t));
          },
          py::arg("rate_hz") = 100.0, py::arg("t") = py::none(),
          "The trajectory sampled at rate_hz from 0 to tf (the last sample exactly at tf; the "
          "samples of `ecotraj solve --out`), or at the times t (1-D, in [0, tf]) when given.")
      .def("__repr__", [](const Solution& x) {
        return std::string("<ecotraj.Solution ") + ocp::ToString(x.s.status) + ", " +
               std::to_string(x.s.energy.energy_j) + " J>";
      });

  m.def(
      "solve",
      [](std::shared_ptr<dynamics::Robot> robot, const py::object& q0, const py::object& qf,
         double tf, int segments, int degree, double knot_grading, int max_iterations,
         const py::object& limits, bool verify) {
        ocp::Task task{ToVector(q0, "q0"), ToVector(qf, "qf"), tf};
        std::string why;
        if (!ocp::CheckTask(robot->model, task, &why)) throw py::value_error(why);
        ocp::OracleOptions options;
        options.segments = segments;
        options.degree = degree;
        options.knot_grading = knot_grading;
        options.max_iterations = max_iterations;
        options.limits = LimitsSwitch(limits);
        options.verify = verify;
        if (!options.IsValid(&why)) throw py::value_error(why);
        if (const std::string w = ocp::ShorterGoalWarning(robot->model, task); !w.empty()) {
          Warn(w);
        }
        auto out = std::make_shared<Solution>();
        {
          py::gil_scoped_release release;
          const ocp::MinEnergyOracle oracle(*robot, options);
          out->s = oracle.Solve(task);
        }
        out->robot = std::move(robot);
        out->task = std::move(task);
        return out;
      },
      py::arg("robot"), py::arg("q0"), py::arg("qf"), py::arg("tf"), py::kw_only(),
      py::arg("segments") = 12, py::arg("degree") = 5, py::arg("knot_grading") = 0.9,
      py::arg("max_iterations") = 500, py::arg("limits") = true, py::arg("verify") = true,
      "The minimum-energy trajectory from q0 to qf (rad, (n,)) in tf seconds, rest to rest: "
      "the oracle, verified by simulation, as `ecotraj solve` (same options: segments, degree, "
      "knot_grading, max_iterations, limits=True/False or \"on\"/\"off\"; verify=False skips the "
      "simulation check). Raises ValueError with the library's message for an invalid task or "
      "options; a solve that does not converge is a status, not an exception. Warns when a "
      "joint could reach its goal the short way round. Releases the GIL while solving.");
}

}  // namespace ecotraj::python
