// The "limits" part of the JSON and text output of `ecotraj solve` and `ecotraj plan`: a
// dense limit check (ocp/limits.h) as
//   {"feasible": bool, "max_torque_ratio": x, "max_velocity_ratio": x,
//    "max_position_violation_rad": x,
//    "active": [{"joint": "elbow_joint", "kind": "torque", "peak": 1.0, "violated": false}, ...]}
// (peak: |u|/effort or |v|/velocity, or the position excursion past a bound in rad).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "ecotraj/ocp/limits.h"

namespace ecotraj::cli {

nlohmann::ordered_json LimitsJson(const ocp::LimitsReport& report);

/// One line: "held (torque 0.97, velocity 0.41 of the limits; active: elbow_joint torque)" or
/// "EXCEEDED (...)".
std::string LimitsLine(const ocp::LimitsReport& report);

}  // namespace ecotraj::cli
