// meta.json, the description of a dataset beside its samples.csv (samples_file.h). This file is
// its one writer and its one reader. JSON with, in this order:
//   format "ecotraj-dataset", version 1, ecotraj_version, system,
//   robot       name, urdf and actuators (paths), their hashes, joints (names),
//   identity    identity.h,
//   config      the dataset config's JSON as read,
//   solver      degree, segments, knot_grading, quadrature_points, max_iterations,
//               function_tolerance, max_terminal_position_error,
//   counts      trajectories (written to samples.csv), samples, failed, grid_pairs,
//               filtered_by_requirements, skipped_poses,
//   skipped     the skipped poses, each with the reason,
//   failures    [{traj, failure}],
//   trajectories  one TrajectoryRecord per task, in index order.
// It holds no timings, so it is byte-identical for any number of threads.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/grid.h"
#include "ecotraj/ocp/dataset/identity.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/ocp/verifier.h"

namespace ecotraj::ocp {

/// What a dataset records of one task: its entry in meta.json's "trajectories" (keys traj, q0,
/// qf, tf, x0, xf, status, iterations, energy_j, prior_energy_j, verification, failure, samples).
struct TrajectoryRecord {
  int traj = 0;  ///< the task's index
  Task task;
  /// Cartesian grids only: the start and goal tool positions (m); empty otherwise.
  Eigen::VectorXd start_coordinates, goal_coordinates;
  /// The oracle solved the task. False when it refused it: the solver fields below are then
  /// not recorded.
  bool solved = false;
  std::string status;  ///< ToString of the oracle's status
  int iterations = 0;
  double energy_j = 0.0;        ///< energy of the optimum (J)
  double prior_energy_j = 0.0;  ///< energy of the cubic prior (J)
  /// The CVODES re-simulation: integrated, terminal position and velocity errors, maximum
  /// deviation and energy (its message and step count are not recorded).
  Verification verification;
  std::string failure;  ///< why the task has no rows in samples.csv; empty when it has
  int samples = 0;      ///< its rows in samples.csv (0 when failed)

  bool ok() const { return failure.empty(); }
};

/// DIR/meta.json.
std::string MetaFilePath(const std::string& dir);

/// Writes meta.json at `path` atomically for the dataset of `tasks`, with one record per task
/// (records[k].traj == k); the counts follow from the records.
void WriteMetaFile(const std::string& path, const DatasetConfig& config,
                   const dynamics::Robot& robot, const DatasetIdentity& identity,
                   const GridExpansion& tasks, const std::vector<TrajectoryRecord>& records);

/// What a reader of meta.json gets.
struct DatasetMeta {
  std::string system;
  std::string robot;                ///< the robot's name
  std::vector<std::string> joints;  ///< its joint names (nv of them)
  DatasetIdentity identity;
  int trajectories = 0, samples = 0, failed = 0;  ///< the counts
  std::vector<TrajectoryRecord> records;
};

/// Reads meta.json. Throws DatasetError naming the file when it cannot be read or is not a
/// dataset meta file (invalid JSON, a missing or mistyped key).
DatasetMeta ReadMetaFile(const std::string& path);

}  // namespace ecotraj::ocp
