#include "ecotraj/experiments/cli/limits_json.h"

#include <sstream>

namespace ecotraj::cli {

nlohmann::ordered_json LimitsJson(const ocp::LimitsReport& report) {
  nlohmann::ordered_json active = nlohmann::ordered_json::array();
  for (const ocp::ActiveLimit& a : report.active) {
    active.push_back({{"joint", a.joint_name},
                      {"kind", ocp::ToString(a.kind)},
                      {"peak", a.peak},
                      {"violated", a.violated}});
  }
  nlohmann::ordered_json j;
  j["feasible"] = report.feasible;
  j["max_torque_ratio"] = report.max_torque_ratio;
  j["max_velocity_ratio"] = report.max_velocity_ratio;
  j["max_position_violation_rad"] = report.max_position_violation_rad;
  j["active"] = active;
  j["samples"] = report.samples;
  j["screened"] = report.screened;
  return j;
}

std::string LimitsLine(const ocp::LimitsReport& report) {
  std::ostringstream os;
  os.precision(4);
  os << (report.feasible ? "held" : "EXCEEDED") << " (peak torque " << report.max_torque_ratio
     << ", velocity " << report.max_velocity_ratio << " of the limits, position "
     << report.max_position_violation_rad << " rad past them";
  if (!report.active.empty()) {
    os << "; active:";
    for (const ocp::ActiveLimit& a : report.active) {
      os << " " << a.joint_name << " " << ocp::ToString(a.kind)
         << (a.violated ? " (exceeded)" : "");
    }
  }
  os << ")";
  return os.str();
}

}  // namespace ecotraj::cli
