// Dataset configs: the grid of tasks of the paper's Table I and the two evaluation sets, read
// from a JSON file ("format": "ecotraj-dataset-config", "version": 1; every key is documented in
// experiments/datasets/README.md). Numbers may be written as expressions of pi ("-3*pi/4").
//
// A config is validated when it is read: an unknown or duplicate key, a missing or malformed
// value, a value outside its domain (an inverted range lo > hi, max_terminal_position_error <= 0,
// a non-integer or negative count, seed or index, sizes beyond the bounds below), or an
// inconsistent grid throws DatasetError naming the file and the key. Grid coordinates are joint
// angles (rad, one axis per joint) or, for a UR arm, tool positions x, y, z (m) in the root frame
// with one fixed orientation (coordinate_map.h).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ecotraj/ocp/dataset/dataset_error.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::ocp {

/// Sizes a config may ask for, refused when it is read (before a grid is expanded): the grid's
/// (tf, start, goal) combinations (also the bound of every axis's samples and of an evaluation
/// set's count), and the samples of one trajectory (tf_s's upper end x sample_rate_hz + 1).
constexpr int kMaxGridTasks = 1000000;
constexpr int kMaxTrajectorySamples = 1000000;

/// `samples` evenly spaced values from `lo` to `hi` inclusive (lo alone when samples == 1).
struct GridAxis {
  double lo = 0.0;
  double hi = 0.0;
  int samples = 1;
  std::vector<double> Values() const;
};

/// A filter on (start, goal) pairs of grid coordinates (joint angles or Cartesian positions);
/// the comparisons are strict up to a relative tolerance of 1e-9:
///   abs_goal_greater  |goal_i| > |start_i|
///   min_abs_delta     |goal_i - start_i| > value
///   not_equal         goal_i != start_i
///   increase          goal_i - start_i > value
///   min_l1_delta      sum_i |goal_i - start_i| > value
struct Requirement {
  std::string type;
  int index = 0;  ///< coordinate i (ignored by min_l1_delta)
  double value = 0.0;
  bool Holds(const Eigen::VectorXd& start, const Eigen::VectorXd& goal) const;
};

/// True when every requirement holds for (start, goal).
bool AllHold(const std::vector<Requirement>& requirements, const Eigen::VectorXd& start,
             const Eigen::VectorXd& goal);

/// A seeded random evaluation set (evaluation_set.h).
struct EvaluationSetConfig {
  int count = 0;
  unsigned seed = 0;
  double margin = 0.0;     ///< added on both sides of every coordinate range (rad or m)
  double tf_margin = 0.0;  ///< added on both sides of the tf range (s)
  bool outside = false;

  /// Checks count >= 0, margins >= 0 and, for a non-empty outside set, margin > 0. On failure
  /// returns false and writes the problem.
  bool IsValid(std::string* error) const;
};

struct DatasetConfig {
  std::string system;  ///< name used in reports, e.g. "pendulum"
  std::string robot;   ///< shipped robot name or URDF path (relative to the config file)
  double sample_rate_hz = 100.0;
  GridAxis tf;  ///< s
  bool cartesian = false;
  std::vector<GridAxis> start, goal;  ///< per joint, or x, y, z when cartesian
  std::string ik_branch;              ///< cartesian: UR IK branch name (ur_kinematics.h)
  std::string ur_geometry = "ur5e";   ///< cartesian: DH geometry of the arm
  Eigen::Vector3d orientation_rpy = Eigen::Vector3d::Zero();  ///< cartesian: tool rpy in the root
  /// cartesian: rad, one per joint; the starts' 2pi-equivalents are the nearest to it (empty: the
  /// default of coordinate_map.h)
  Eigen::VectorXd reference_configuration;
  std::vector<Requirement> requirements;
  OracleOptions oracle;
  double max_terminal_position_error = 1e-4;  ///< rad; larger verification errors fail a task
  EvaluationSetConfig inside, outside;
  std::string source;  ///< the file it was read from (for messages)
  std::string text;    ///< the config file's exact text (hashed into the dataset's identity)
};

/// Parses and validates a config's JSON text; `source` names it in messages.
DatasetConfig ParseDatasetConfig(const std::string& json_text, const std::string& source);

/// Reads and validates a config file. A robot given as a relative path is made relative to the
/// config file's folder.
DatasetConfig ReadDatasetConfig(const std::string& path);

/// The folder of the shipped dataset configs (SYSTEM.json): $ECOTRAJ_DATASETS_DIR if set, else the
/// installed share/ecotraj/datasets (experiments/datasets/ in the source tree).
std::string DatasetConfigDirectory();

}  // namespace ecotraj::ocp
