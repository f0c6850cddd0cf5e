// A fixed-time, rest-to-rest point-to-point task: move from q0 to qf in tf seconds, starting and
// ending at rest (v(0) = v(tf) = 0).
#pragma once

#include <Eigen/Core>
#include <string>

#include "ecotraj/dynamics/model.h"

namespace ecotraj::ocp {

struct Task {
  Eigen::VectorXd q0;  ///< start configuration, rad
  Eigen::VectorXd qf;  ///< goal configuration, rad
  double tf = 0.0;     ///< duration, s
};

/// Checks a task against a robot: sizes, finiteness, tf > 0, q0 and qf within the joint limits.
/// On failure returns false and writes a message naming the problem, e.g.
/// "q0 has 5 entries, the ur5e has 6 joints" or "qf[2] = 3.5 is above the upper limit 3.14159 of
/// elbow_joint". Never throws.
bool CheckTask(const dynamics::Model& model, const Task& task, std::string* error);

}  // namespace ecotraj::ocp
