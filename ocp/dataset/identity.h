// The identity of a dataset: what makes two runs produce the same files. It covers the config
// file's bytes, the robot's URDF and actuator files' bytes and the task list. A dataset
// directory records the identity it is for (in meta.json, and in its partial store's manifest
// while it is being generated); generation and merging refuse a directory of another identity.
#pragma once

#include <string>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/grid.h"

namespace ecotraj::ocp {

struct DatasetIdentity {
  std::string config_hash;     ///< HashBytes of DatasetConfig::text
  std::string urdf_hash;       ///< HashBytes of the URDF file; "" for a robot without files
  std::string actuators_hash;  ///< HashBytes of the actuator file; "" likewise
  int tasks = 0;               ///< number of tasks
  std::string tasks_hash;      ///< HashBytes of the tasks' indices, tf, q0 and qf as text

  bool operator==(const DatasetIdentity& other) const;
  bool operator!=(const DatasetIdentity& other) const { return !(*this == other); }
};

/// The identity of the dataset of `tasks` (a grid or an evaluation set of `config`). Throws
/// DatasetError when a robot file cannot be read.
DatasetIdentity IdentityOf(const DatasetConfig& config, const dynamics::Robot& robot,
                           const GridExpansion& tasks);

}  // namespace ecotraj::ocp
