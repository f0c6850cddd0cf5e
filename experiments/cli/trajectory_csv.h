// CSV form of a trajectory: header `t,q_1..q_n,v_1..v_n,a_1..a_n,u_1..u_n,power_w`, one row per
// sample at `rate_hz` from t = 0 to t = tf inclusive (the last row exactly at tf), full double
// precision. u is the inverse-dynamics torque (friction included), power_w = sum r u^2 + v u.
#pragma once

#include <string>

#include "ecotraj/dynamics/model.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::cli {

std::string TrajectoryCsv(const dynamics::Model& model, const ocp::Trajectory& trajectory,
                          double rate_hz);

}  // namespace ecotraj::cli
