#include "ecotraj/ocp/task.h"

#include <cmath>
#include <sstream>

#include "ecotraj/dynamics/joint_wrap.h"

namespace ecotraj::ocp {
namespace {

bool CheckConfiguration(const dynamics::Model& model, const Eigen::VectorXd& q, const char* what,
                        std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  const int n = model.nv();
  if (q.size() != n) {
    std::ostringstream os;
    os << what << " has " << q.size() << (q.size() == 1 ? " entry" : " entries") << ", the "
       << model.name << " has " << n << (n == 1 ? " joint" : " joints");
    return fail(os.str());
  }
  for (int i = 0; i < n; ++i) {
    std::ostringstream os;
    os << what << "[" << i << "] = " << q(i);
    if (!std::isfinite(q(i))) return fail(os.str() + " is not finite");
    const dynamics::JointLimits& l = model.limits[i];
    if (q(i) < l.lower) {
      os << " is below the lower limit " << l.lower << " of " << model.joint_names[i];
      return fail(os.str());
    }
    if (q(i) > l.upper) {
      os << " is above the upper limit " << l.upper << " of " << model.joint_names[i];
      return fail(os.str());
    }
  }
  return true;
}

}  // namespace

bool CheckTask(const dynamics::Model& model, const Task& task, std::string* error) {
  if (!CheckConfiguration(model, task.q0, "q0", error)) return false;
  if (!CheckConfiguration(model, task.qf, "qf", error)) return false;
  if (!std::isfinite(task.tf) || task.tf <= 0.0) {
    if (error) {
      std::ostringstream os;
      os << "tf = " << task.tf << " must be a finite duration > 0 s";
      *error = os.str();
    }
    return false;
  }
  return true;
}

std::vector<int> JointsWithShorterGoal(const dynamics::Model& model, const Task& task) {
  std::vector<int> out;
  for (int i = 0; i < model.nv(); ++i) {
    const double q0 = task.q0(i), qf = task.qf(i);
    const dynamics::JointLimits& l = model.limits[i];
    const double nearer = dynamics::NearestEquivalent(qf, q0, l.lower, l.upper);
    if (std::abs(nearer - q0) < std::abs(qf - q0) - 1e-9) out.push_back(i);
  }
  return out;
}

std::string ShorterGoalWarning(const dynamics::Model& model, const Task& task) {
  const std::vector<int> joints = JointsWithShorterGoal(model, task);
  if (joints.empty()) return "";
  std::ostringstream os;
  os << "warning: ";
  for (size_t k = 0; k < joints.size(); ++k) {
    const int i = joints[k];
    const dynamics::JointLimits& l = model.limits[i];
    os << (k ? ", " : "") << model.joint_names[i] << " (qf[" << i << "] = " << task.qf(i) << " -> "
       << dynamics::NearestEquivalent(task.qf(i), task.q0(i), l.lower, l.upper) << ")";
  }
  os << (joints.size() == 1 ? " could reach its goal" : " could reach their goals")
     << " the short way within " << (joints.size() == 1 ? "its" : "their")
     << " limits; the task is solved as given";
  return os.str();
}

}  // namespace ecotraj::ocp
