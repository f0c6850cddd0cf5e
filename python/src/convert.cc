#include <cmath>
#include <filesystem>
#include <sstream>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/python/src/bindings.h"

namespace ecotraj::python {

namespace {

std::string ShapeText(const py::array& a) {
  std::ostringstream os;
  os << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) os << (i ? ", " : "") << a.shape(i);
  os << (a.ndim() == 1 ? ",)" : ")");
  return os.str();
}

// The most samples of a trajectory (those of the command line's CSV, kMaxCsvRows).
constexpr double kMaxSamples = 1000000;

}  // namespace

void RethrowMissing(const std::string& path, const std::function<void()>& load) {
  try {
    load();
  } catch (const Error& e) {
    std::error_code ec;
    if (!path.empty() && !std::filesystem::exists(path, ec)) throw MissingFile(e.what());
    throw;
  }
}

Array ToArray(const py::handle& obj, const std::string& what) {
  Array a = Array::ensure(obj);
  if (!a) {
    throw py::value_error(what + " is not an array of numbers (it cannot be converted to float64)");
  }
  return a;
}

Eigen::VectorXd ToVector(const py::handle& obj, const std::string& what) {
  const Array a = ToArray(obj, what);
  if (a.ndim() != 1) {
    throw py::value_error(what + " must be a 1-D array, not of shape " + ShapeText(a));
  }
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
}

double ToFinite(double x, const std::string& what) {
  if (!std::isfinite(x)) throw py::value_error(what + " must be a finite number");
  return x;
}

void Warn(const std::string& message) {
  if (PyErr_WarnEx(PyExc_UserWarning, message.c_str(), 1) != 0) throw py::error_already_set();
}

py::dict LimitsDict(const ocp::LimitsReport& report) {
  py::list active;
  for (const ocp::ActiveLimit& a : report.active) {
    py::dict d;
    d["joint"] = a.joint_name;
    d["kind"] = ocp::ToString(a.kind);
    d["peak"] = a.peak;
    d["violated"] = a.violated;
    active.append(d);
  }
  py::dict j;
  j["feasible"] = report.feasible;
  j["max_torque_ratio"] = report.max_torque_ratio;
  j["max_velocity_ratio"] = report.max_velocity_ratio;
  j["max_position_violation_rad"] = report.max_position_violation_rad;
  j["active"] = active;
  j["samples"] = report.samples;
  j["screened"] = report.screened;
  return j;
}

const RowMatrix& SampledTrajectory::U() const {
  if (!u) {
    const dynamics::Model& model = robot->model;
    dynamics::Data data(model);
    RowMatrix out(q.rows(), q.cols());
    Eigen::VectorXd qk(model.nv()), vk(model.nv()), ak(model.nv());
    for (Eigen::Index k = 0; k < q.rows(); ++k) {
      qk = q.row(k).transpose();
      vk = v.row(k).transpose();
      ak = a.row(k).transpose();
      out.row(k) = dynamics::Rnea(model, data, qk, vk, ak).transpose();
    }
    u = std::move(out);
  }
  return *u;
}

const Eigen::VectorXd& SampledTrajectory::Power() const {
  if (!power_w) {
    const RowMatrix& torque = U();
    Eigen::VectorXd p(q.rows());
    Eigen::VectorXd vk(q.cols()), uk(q.cols());
    for (Eigen::Index k = 0; k < q.rows(); ++k) {
      vk = v.row(k).transpose();
      uk = torque.row(k).transpose();
      p(k) = dynamics::ElectricalPower<double>(robot->model, vk, uk).total();
    }
    power_w = std::move(p);
  }
  return *power_w;
}

Eigen::VectorXd SampleTimes(double tf, double rate_hz) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw py::value_error("rate_hz must be a finite rate > 0 Hz");
  }
  // As the command line's CSV (experiments/cli/trajectory_csv.cc).
  const double steps = std::max(1.0, std::ceil(tf * rate_hz - 1e-9));
  if (!(steps + 1 <= kMaxSamples)) {
    throw py::value_error("rate_hz gives more than a million samples over the trajectory");
  }
  const int n = static_cast<int>(steps);
  Eigen::VectorXd t(n + 1);
  for (int k = 0; k <= n; ++k) t(k) = k == n ? tf : k / rate_hz;
  return t;
}

Eigen::VectorXd RequestedTimes(double tf, double rate_hz, const py::object& times) {
  if (times.is_none()) return SampleTimes(tf, rate_hz);
  const Eigen::VectorXd t = ToVector(times, "t");
  if (t.size() > kMaxSamples) throw py::value_error("t has more than a million entries");
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    if (!(t(k) >= 0.0 && t(k) <= tf)) {
      throw py::value_error("t[" + std::to_string(k) + "] is not a time in [0, tf]");
    }
  }
  return t;
}

std::shared_ptr<SampledTrajectory> Sample(std::shared_ptr<const dynamics::Robot> robot,
                                          const ocp::Trajectory& trajectory,
                                          const Eigen::VectorXd& t) {
  auto s = std::make_shared<SampledTrajectory>();
  const int n = robot->model.nv();
  const Eigen::Index m = t.size();
  s->robot = std::move(robot);
  s->t = t;
  s->q.resize(m, n);
  s->v.resize(m, n);
  s->a.resize(m, n);
  Eigen::VectorXd q(n), v(n), a(n);
  for (Eigen::Index k = 0; k < m; ++k) {
    trajectory.Evaluate(t(k), q, v, a);
    s->q.row(k) = q.transpose();
    s->v.row(k) = v.transpose();
    s->a.row(k) = a.transpose();
  }
  s->U();
  s->Power();
  return s;
}

}  // namespace ecotraj::python
