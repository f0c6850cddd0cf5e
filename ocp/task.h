// A fixed-time, rest-to-rest point-to-point task: move from q0 to qf in tf seconds, starting and
// ending at rest (v(0) = v(tf) = 0).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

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

/// The joints i (ascending) whose goal has a 2pi-equivalent qf_i + 2 pi k within the joint's
/// limits (every k for a continuous joint) nearer q0_i than qf_i itself (by more than 1e-9 rad):
/// the task turns them the long way round. Joints of non-finite angles are never listed. Needs
/// q0 and qf of model.nv() entries (CheckTask).
std::vector<int> JointsWithShorterGoal(const dynamics::Model& model, const Task& task);

/// One line (no newline) naming those joints with their nearer goal, e.g.
/// "warning: shoulder_pan_joint (qf[0] = 3 -> -3.28319) could reach its goal the short way
/// within its limits; the task is solved as given", or "" when there is none.
std::string ShorterGoalWarning(const dynamics::Model& model, const Task& task);

}  // namespace ecotraj::ocp
