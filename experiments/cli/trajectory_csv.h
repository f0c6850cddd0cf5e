// CSV form of a trajectory: header `t,q_1..q_n,v_1..v_n,a_1..a_n,u_1..u_n,power_w`, one row per
// sample at `rate_hz` from t = 0 to t = tf inclusive (the last row exactly at tf), full double
// precision. u is the inverse-dynamics torque (friction included), power_w = sum r u^2 + v u.
// At most kMaxCsvRows rows are written (a few hundred MB for a 6-joint arm); CsvRows refuses more
// before anything is computed.
#pragma once

#include <string>

#include "ecotraj/dynamics/model.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::cli {

constexpr long kMaxCsvRows = 1000000;

/// Rows of a CSV of a trajectory of duration tf at rate_hz (both ends included). Throws
/// InputError naming `rate_option` unless the rate is finite and > 0 and the rows are at most
/// kMaxCsvRows.
long CsvRows(double tf, double rate_hz, const std::string& rate_option);

/// The CSV text. `note`, when not empty, is written first as a comment line "# note" (used to
/// mark a trajectory that is not an optimum).
std::string TrajectoryCsv(const dynamics::Model& model, const ocp::Trajectory& trajectory,
                          double rate_hz, const std::string& note = "");

}  // namespace ecotraj::cli
