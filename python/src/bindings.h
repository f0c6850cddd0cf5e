// Shared pieces of the Python module: conversions between numpy arrays and Eigen with the
// checks that turn bad input into ValueError, the Python-side objects that hold C++ results,
// and the registration functions of each part of the module.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/limits.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::python {

namespace py = pybind11;

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A file the library could not read because it does not exist: FileNotFoundError in Python,
/// with the library's message.
class MissingFile : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Runs `load` (a loader of the file at `path`); an ecotraj::Error it throws while `path` does
/// not exist becomes MissingFile with the same message.
void RethrowMissing(const std::string& path, const std::function<void()>& load);

/// `obj` as a C-contiguous float64 array (anything numpy converts); ValueError naming `what`
/// otherwise.
Array ToArray(const py::handle& obj, const std::string& what);
/// A 1-D array of any length (the library checks the length); ValueError if not 1-D or not
/// numbers.
Eigen::VectorXd ToVector(const py::handle& obj, const std::string& what);
/// A finite number; ValueError otherwise.
double ToFinite(double x, const std::string& what);

/// True, False, "on" or "off" (the command line's --limits); ValueError otherwise.
bool LimitsSwitch(const py::object& limits);

/// Raises a Python UserWarning (an error when warnings are errors).
void Warn(const std::string& message);

/// The ocp::LimitsReport as the command line's JSON "limits" object: a dict of feasible,
/// max_torque_ratio, max_velocity_ratio, max_position_violation_rad, active (list of dicts of
/// joint, kind, peak, violated), samples, screened.
py::dict LimitsDict(const ocp::LimitsReport& report);

/// A robot's trajectory sampled at times t: q, v, a, and the inverse-dynamics torque u and the
/// electrical power computed on first use (as the command line's CSV: u = RNEA with friction,
/// power_w = sum r u^2 + v u).
struct SampledTrajectory {
  std::shared_ptr<const dynamics::Robot> robot;
  Eigen::VectorXd t;
  RowMatrix q, v, a;
  mutable std::optional<RowMatrix> u;
  mutable std::optional<Eigen::VectorXd> power_w;

  const RowMatrix& U() const;
  const Eigen::VectorXd& Power() const;
};

/// The sample times of the command line's CSV at rate_hz on [0, tf]: k / rate, the last exactly
/// tf, at least 2 samples. ValueError for a rate that is not finite and > 0 or more than a million
/// samples.
Eigen::VectorXd SampleTimes(double tf, double rate_hz);
/// `trajectory` at times `t`, u and power computed at once.
std::shared_ptr<SampledTrajectory> Sample(std::shared_ptr<const dynamics::Robot> robot,
                                          const ocp::Trajectory& trajectory,
                                          const Eigen::VectorXd& t);
/// Times from Python: `times` (1-D, finite, in [0, tf]) when given, else SampleTimes.
Eigen::VectorXd RequestedTimes(double tf, double rate_hz, const py::object& times);

void RegisterRobot(py::module_& m);
void RegisterSolve(py::module_& m);
void RegisterPlanner(py::module_& m);
void RegisterLearning(py::module_& m);

}  // namespace ecotraj::python
