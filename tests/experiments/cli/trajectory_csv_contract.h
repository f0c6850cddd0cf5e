// The contract of the trajectory CSV that `ecotraj solve --out` and `ecotraj plan --out` write
// (experiments/cli/trajectory_csv.h), checked on a file: the columns, one row per sample from
// t = 0 to tf inclusive at the rate, the task's boundary conditions in the first and last rows,
// u = RNEA(q, v, a) and power_w = sum r u^2 + v u in every row.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/task.h"
#include "tests/common/tables.h"

namespace ecotraj::cli::testing {

/// The header: t, then q_i, v_i, a_i, u_i for i = 1..n, then power_w.
inline std::vector<std::string> TrajectoryCsvHeader(int n) {
  std::vector<std::string> header = {"t"};
  for (const char* name : {"q", "v", "a", "u"}) {
    for (int i = 1; i <= n; ++i) header.push_back(std::string(name) + "_" + std::to_string(i));
  }
  header.push_back("power_w");
  return header;
}

/// Checks the CSV at `path` written for `task` at `rate_hz` on `robot`; returns its numbers
/// (empty when the header is wrong).
inline test::NumericTable ExpectTrajectoryCsv(const std::string& path, const dynamics::Robot& robot,
                                              const ocp::Task& task, double rate_hz) {
  SCOPED_TRACE(path);
  const int n = robot.model.nv();
  const test::NumericTable csv = test::ToNumbers(test::ReadCsvFile(path));
  EXPECT_EQ(csv.header, TrajectoryCsvHeader(n));
  if (csv.header != TrajectoryCsvHeader(n)) return {};
  // Samples k / rate for k < steps and tf itself, steps = ceil(tf rate) (at least 1).
  const int steps = std::max(1, static_cast<int>(std::ceil(task.tf * rate_hz - 1e-9)));
  EXPECT_EQ(csv.rows.size(), static_cast<std::size_t>(steps + 1));
  if (csv.rows.size() != static_cast<std::size_t>(steps + 1)) return csv;
  dynamics::Data data(robot.model);
  for (int k = 0; k <= steps; ++k) {
    const std::vector<double>& row = csv.rows[k];
    const double t = row[0];
    EXPECT_EQ(t, k == steps ? task.tf : k / rate_hz) << "row " << k;
    Eigen::VectorXd q(n), v(n), a(n), u(n);
    for (int i = 0; i < n; ++i) {
      q(i) = row[1 + i];
      v(i) = row[1 + n + i];
      a(i) = row[1 + 2 * n + i];
      u(i) = row[1 + 3 * n + i];
    }
    const Eigen::VectorXd tau = dynamics::Rnea(robot.model, data, q, v, a);
    double power = 0;
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(u(i), tau(i), 1e-12 * std::max(1.0, std::abs(tau(i))))
          << "row " << k << ": u_" << i + 1 << " is not RNEA(q, v, a)";
      power += robot.model.actuators[i].r * u(i) * u(i) + v(i) * u(i);
    }
    EXPECT_NEAR(row.back(), power, 1e-12 * std::max(1.0, std::abs(power))) << "row " << k;
    if (k == 0 || k == steps) {
      const Eigen::VectorXd& end = k == 0 ? task.q0 : task.qf;
      EXPECT_LE((q - end).cwiseAbs().maxCoeff(), 1e-12) << "row " << k << ": not at q0 / qf";
      EXPECT_LE(v.cwiseAbs().maxCoeff(), 1e-12) << "row " << k << ": not at rest";
    }
  }
  return csv;
}

}  // namespace ecotraj::cli::testing
