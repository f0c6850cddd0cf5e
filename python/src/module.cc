// The compiled part of the Python package `ecotraj` (python/ecotraj/__init__.py re-exports it).
#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/python/src/bindings.h"

namespace ecotraj::python {
namespace {

void RegisterTrajectory(py::module_& m) {
  using T = SampledTrajectory;
  const auto ref = py::return_value_policy::reference_internal;
  py::class_<T, std::shared_ptr<T>>(
      m, "Trajectory",
      "A trajectory sampled at times t: arrays t (k,), q, v, a, u (k, n) and power_w (k,), SI "
      "units and radians. u (inverse dynamics with friction, N m) and power_w (sum r u^2 + v u, "
      "W) are computed on first access. The arrays are read-only views.")
      .def_property_readonly(
          "t", [](const T& s) -> const Eigen::VectorXd& { return s.t; }, ref,
          "Sample times (k,), s.")
      .def_property_readonly(
          "q", [](const T& s) -> const RowMatrix& { return s.q; }, ref,
          "Joint positions (k, n), rad.")
      .def_property_readonly(
          "v", [](const T& s) -> const RowMatrix& { return s.v; }, ref,
          "Joint velocities (k, n), rad/s.")
      .def_property_readonly(
          "a", [](const T& s) -> const RowMatrix& { return s.a; }, ref,
          "Joint accelerations (k, n), rad/s^2.")
      .def_property_readonly(
          "u", [](const T& s) -> const RowMatrix& { return s.U(); }, ref,
          "Joint torques (k, n) by inverse dynamics with friction, N m.")
      .def_property_readonly(
          "power_w", [](const T& s) -> const Eigen::VectorXd& { return s.Power(); }, ref,
          "Electrical power (k,), W: sum_i r_i u_i^2 + v_i u_i (negative: regenerated).")
      .def_property_readonly(
          "energy_j",
          [](const T& s) {
            // Trapezoidal integral of the sampled power (a quick estimate; the solution's and
            // the plan's energy_j are the accurate ones).
            const Eigen::VectorXd& p = s.Power();
            double e = 0.0;
            for (Eigen::Index k = 1; k < p.size(); ++k) {
              e += 0.5 * (p(k) + p(k - 1)) * (s.t(k) - s.t(k - 1));
            }
            return e;
          },
          "Trapezoidal integral of power_w over t, J: an estimate from the samples (the "
          "solution's or plan's energy_j is the accurate energy).")
      .def("__len__", [](const T& s) { return s.t.size(); })
      .def("__repr__", [](const T& s) {
        return "<ecotraj.Trajectory of " + std::to_string(s.t.size()) + " samples, " +
               std::to_string(s.q.cols()) + " joints>";
      });
}

}  // namespace
}  // namespace ecotraj::python

PYBIND11_MODULE(_ecotraj, m) {
  namespace py = pybind11;
  using namespace ecotraj::python;
  m.doc() =
      "ecotraj: near-minimum-energy point-to-point robot trajectories (the C++ library's Python "
      "module). Arrays are numpy float64, units SI, angles in radians.";
  m.attr("__version__") = ECOTRAJ_VERSION;

  // Every refusal of the library: ecotraj.Error, a ValueError, with the library's message; a
  // file that does not exist: FileNotFoundError with the library's message.
  static py::exception<ecotraj::Error> error(m, "Error", PyExc_ValueError);
  error.doc() =
      "Raised for input the library refuses (a ValueError), with the library's message naming "
      "the problem.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const MissingFile& e) {
      PyErr_SetString(PyExc_FileNotFoundError, e.what());
    } catch (const ecotraj::Error& e) {
      error(e.what());
    }
  });

  RegisterTrajectory(m);
  RegisterRobot(m);
  RegisterSolve(m);
  RegisterLearning(m);
  RegisterPlanner(m);
}
