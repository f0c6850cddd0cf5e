// ecotraj.Robot: loading (dynamics/robot_loader.h), limits and the rigid-body algorithms
// (dynamics/rnea.h, dynamics/power.h) on single or batched states.
#include <cmath>
#include <limits>

#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/python/src/bindings.h"

namespace ecotraj::python {
namespace {

using RobotPtr = std::shared_ptr<const dynamics::Robot>;

// The states (k, n) of `obj` ((n,) is k = 1, `batched` false); ValueError for a wrong shape or
// a non-finite entry.
RowMatrix States(const dynamics::Robot& robot, const py::handle& obj, const std::string& what,
                 bool* batched) {
  const Array a = ToArray(obj, what);
  const int n = robot.model.nv();
  const bool ok = (a.ndim() == 1 && a.shape(0) == n) || (a.ndim() == 2 && a.shape(1) == n);
  if (!ok) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) {
      shape += (i ? ", " : "") + std::to_string(a.shape(i));
    }
    shape += a.ndim() == 1 ? ",)" : ")";
    throw py::value_error(what + " has shape " + shape + "; the " + robot.name + " has " +
                          std::to_string(n) + " joints: expected (" + std::to_string(n) +
                          ",) or (k, " + std::to_string(n) + ")");
  }
  *batched = a.ndim() == 2;
  const Eigen::Index k = *batched ? a.shape(0) : 1;
  RowMatrix x = Eigen::Map<const RowMatrix>(a.data(), k, n);
  for (Eigen::Index r = 0; r < k; ++r) {
    for (int c = 0; c < n; ++c) {
      if (!std::isfinite(x(r, c))) {
        throw py::value_error(what + (*batched ? "[" + std::to_string(r) + ", " : "[") +
                              std::to_string(c) + "] is not finite");
      }
    }
  }
  return x;
}

// q, v, a of the same shape.
struct StateTriple {
  RowMatrix q, v, a;
  bool batched = false;
};

StateTriple Triple(const dynamics::Robot& robot, const py::handle& q, const py::handle& v,
                   const py::handle& a, const std::string& third = "a") {
  StateTriple s;
  bool bv = false, ba = false;
  s.q = States(robot, q, "q", &s.batched);
  s.v = States(robot, v, "v", &bv);
  s.a = States(robot, a, third, &ba);
  if (bv != s.batched || ba != s.batched || s.v.rows() != s.q.rows() || s.a.rows() != s.q.rows()) {
    throw py::value_error("q, v and " + third + " must have the same shape");
  }
  return s;
}

py::object Out(const RowMatrix& x, bool batched) {
  if (batched) return py::cast(x);
  return py::cast(Eigen::VectorXd(x.row(0).transpose()));
}

RowMatrix InverseDynamics(const dynamics::Robot& robot, const StateTriple& s) {
  dynamics::Data data(robot.model);
  RowMatrix u(s.q.rows(), s.q.cols());
  Eigen::VectorXd q, v, a;
  for (Eigen::Index k = 0; k < s.q.rows(); ++k) {
    q = s.q.row(k).transpose();
    v = s.v.row(k).transpose();
    a = s.a.row(k).transpose();
    u.row(k) = dynamics::Rnea(robot.model, data, q, v, a).transpose();
  }
  return u;
}

py::dict Limits(const dynamics::Robot& robot) {
  const int n = robot.model.nv();
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::VectorXd effort(n), velocity(n);
  RowMatrix position(n, 2);
  for (int i = 0; i < n; ++i) {
    const dynamics::JointLimits& l = robot.model.limits[i];
    effort(i) = l.has_effort() ? l.effort : inf;
    velocity(i) = l.has_velocity() ? l.velocity : inf;
    position(i, 0) = l.has_lower() ? l.lower : -inf;
    position(i, 1) = l.has_upper() ? l.upper : inf;
  }
  py::dict d;
  d["effort"] = effort;
  d["velocity"] = velocity;
  d["position"] = position;
  return d;
}

}  // namespace

void RegisterRobot(py::module_& m) {
  using R = dynamics::Robot;
  py::class_<R, std::shared_ptr<R>>(
      m, "Robot",
      "A robot: URDF (kinematics, inertias, limits) and actuator file (motors, friction). Load "
      "with Robot.load. Immutable; may be shared by threads.")
      .def_static(
          "load",
          [](const std::string& name_or_path, const std::string& actuators) {
            std::shared_ptr<R> robot;
            const bool path = name_or_path.find('/') != std::string::npos ||
                              name_or_path.find(".urdf") != std::string::npos;
            RethrowMissing(path ? name_or_path : actuators, [&] {
              robot = std::make_shared<R>(dynamics::LoadRobot(name_or_path, actuators));
            });
            if (!actuators.empty()) {
              RethrowMissing(actuators, [] {});
            }
            return robot;
          },
          py::arg("name_or_path"), py::arg("actuators") = "",
          "Loads a shipped robot by name (\"pendulum\", \"scara\", \"ur5e\") or a URDF file by "
          "path; the actuator file is `actuators` if given, else STEM.actuators.json beside the "
          "URDF. Raises ecotraj.Error (a ValueError) for a malformed robot, FileNotFoundError "
          "for a file that does not exist, each with the library's message.")
      .def_static(
          "shipped", [] { return dynamics::ShippedRobotNames(); },
          "The names of the shipped robots.")
      .def_property_readonly(
          "name", [](const R& r) { return r.name; }, "The URDF's robot name.")
      .def_property_readonly(
          "n", [](const R& r) { return r.model.nv(); }, "Number of movable joints.")
      .def_property_readonly(
          "joint_names", [](const R& r) { return r.model.joint_names; },
          "The movable joints' names, in the order of every array's joint axis.")
      .def_property_readonly(
          "urdf_path", [](const R& r) { return r.urdf_path; }, "The URDF file loaded.")
      .def_property_readonly(
          "actuator_path", [](const R& r) { return r.actuator_path; }, "The actuator file loaded.")
      .def_property_readonly("limits", &Limits,
                             "The joint limits as a dict: 'effort' (n,) N m, 'velocity' (n,) "
                             "rad/s, 'position' (n, 2) rad (lower, upper); an absent limit is "
                             "inf (-inf for a lower bound).")
      .def_property_readonly(
          "joule_coefficients",
          [](const R& r) { return Eigen::VectorXd(r.model.JouleCoefficients()); },
          "r_i of the power model P = sum r_i u_i^2 + v_i u_i, W/(N m)^2, (n,).")
      .def(
          "inverse_dynamics",
          [](const R& r, const py::object& q, const py::object& v, const py::object& a) {
            const StateTriple s = Triple(r, q, v, a);
            return Out(InverseDynamics(r, s), s.batched);
          },
          py::arg("q"), py::arg("v"), py::arg("a"),
          "Joint torques u = M(q) a + C(q, v) v + g(q) + friction (N m) by RNEA, for q, v, a of "
          "shape (n,) or batched (k, n); returns the same shape. ValueError for wrong shapes or "
          "non-finite entries.")
      .def(
          "mass_matrix",
          [](const R& r, const py::object& q_obj) -> py::object {
            bool batched = false;
            const RowMatrix q = States(r, q_obj, "q", &batched);
            const int n = r.model.nv();
            dynamics::Data data(r.model);
            if (!batched) {
              const Eigen::VectorXd qk = q.row(0).transpose();
              return py::cast(Eigen::MatrixXd(dynamics::ComputeMassMatrix(r.model, data, qk)));
            }
            py::array_t<double> out({static_cast<py::ssize_t>(q.rows()),
                                     static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(n)});
            double* p = out.mutable_data();
            for (Eigen::Index k = 0; k < q.rows(); ++k) {
              const Eigen::VectorXd qk = q.row(k).transpose();
              Eigen::Map<RowMatrix>(p + k * n * n, n, n) =
                  dynamics::ComputeMassMatrix(r.model, data, qk);
            }
            return std::move(out);
          },
          py::arg("q"),
          "The joint-space mass matrix M(q) (n, n) with the reflected rotor inertia, for q of "
          "shape (n,); (k, n, n) for q of shape (k, n).")
      .def(
          "electrical_power",
          [](const R& r, const py::object& q, const py::object& v,
             const py::object& a) -> py::object {
            const StateTriple s = Triple(r, q, v, a);
            const RowMatrix u = InverseDynamics(r, s);
            Eigen::VectorXd p(u.rows());
            for (Eigen::Index k = 0; k < u.rows(); ++k) {
              const Eigen::VectorXd vk = s.v.row(k).transpose(), uk = u.row(k).transpose();
              p(k) = dynamics::ElectricalPower<double>(r.model, vk, uk).total();
            }
            if (!s.batched) return py::float_(p(0));
            return py::cast(p);
          },
          py::arg("q"), py::arg("v"), py::arg("a"),
          "Electrical power P = sum r_i u_i^2 + v_i u_i (W) with u the inverse dynamics of "
          "(q, v, a): a float for (n,) inputs, (k,) for batched (k, n) inputs.")
      .def(
          "forward_dynamics",
          [](const R& r, const py::object& q, const py::object& v, const py::object& u) {
            const StateTriple s = Triple(r, q, v, u, "u");
            dynamics::Data data(r.model);
            RowMatrix acc(s.q.rows(), s.q.cols());
            for (Eigen::Index k = 0; k < s.q.rows(); ++k) {
              const Eigen::VectorXd qk = s.q.row(k).transpose(), vk = s.v.row(k).transpose(),
                                    uk = s.a.row(k).transpose();
              acc.row(k) = dynamics::ForwardDynamics(r.model, data, qk, vk, uk).transpose();
            }
            return Out(acc, s.batched);
          },
          py::arg("q"), py::arg("v"), py::arg("u"),
          "Joint accelerations a = M^-1 (u - tau(q, v, 0)) (rad/s^2) under torques u (N m); "
          "shapes as inverse_dynamics.")
      .def("__repr__", [](const R& r) {
        return "<ecotraj.Robot '" + r.name + "', " + std::to_string(r.model.nv()) + " joints>";
      });
}

}  // namespace ecotraj::python
