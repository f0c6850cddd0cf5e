#include "ecotraj/ocp/task.h"

#include <cmath>
#include <sstream>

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

}  // namespace ecotraj::ocp
