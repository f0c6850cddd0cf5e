// The training grid of a dataset config: every (tf, start, goal) combination of the config's
// axes that passes its requirements and whose start and goal map to joint configurations
// (coordinate_map.h; a Cartesian task takes each joint's shortest way from start to goal within
// its limits), in a fixed order (tf, then start, then goal; within start and goal the
// first axis slowest). A task's index is its position in that order and names its trajectory in
// the dataset files.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::ocp {

/// One task of the grid (or of an evaluation set) with its grid coordinates.
struct GridTask {
  int index = 0;
  Task task;
  Eigen::VectorXd start_coordinates, goal_coordinates;  ///< joint angles (rad) or xyz (m)
};

/// The tasks of a grid or an evaluation set, with what was left out.
struct GridExpansion {
  std::vector<GridTask> tasks;       ///< tasks[k].index == k
  int pairs_considered = 0;          ///< combinations (or draws) before filtering
  int pairs_filtered = 0;            ///< removed by the requirements (or the set's ranges)
  std::vector<std::string> skipped;  ///< unreachable or out-of-limit poses, with the reason
};

/// Expands the grid of `config` for `robot`. Throws DatasetError when a joint grid's axes do not
/// match the robot's joints, for an unusable Cartesian setup (coordinate_map.h), or when no task
/// remains.
GridExpansion ExpandGrid(const DatasetConfig& config, const dynamics::Robot& robot);

}  // namespace ecotraj::ocp
