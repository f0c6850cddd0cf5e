// Datasets of optimal trajectories and their residuals against the cubic prior.
//
// A dataset config (JSON, documented in experiments/datasets/README.md) describes a grid of tasks:
// tf samples x start grid x goal grid, filtered by requirements. The grid is either in joint
// space (one axis per joint) or, for a UR arm, in Cartesian space: end-effector positions with one
// fixed orientation, mapped to joints by the closed-form IK on one named branch (unreachable
// poses are reported and skipped). Every task is solved by the oracle and verified by SUNDIALS;
// failures are reported and never written as data. Each successful trajectory is sampled at the
// config's rate from t = 0 to t = tf inclusive.
//
// Files in the output directory DIR:
//   DIR/samples.csv  header traj,xi,t,tf,q0_1..q0_n,qf_1..qf_n,q_1..q_n,prior_1..prior_n,
//                    residual_1..residual_n; one row per sample, full double precision
//                    (%.17g), trajectories in grid order; residual = q - prior, exactly 0 at
//                    xi = 0 and 1, and q = prior + residual exactly.
//   DIR/meta.json    system, robot files and their hashes, the config, solver settings, counts
//                    (`trajectories`, `samples`), per-trajectory energies (optimum and prior),
//                    iterations, verification errors, failures and skipped poses, version.
// Generation is parallel over trajectories; the files are identical for any number of threads.
// Each finished trajectory is kept in DIR/.partial/ (written atomically), so an interrupted run
// continues where it stopped; `shard` i/N computes only the trajectories with index % N == i,
// and the files are assembled once every trajectory is done (from one directory, or after
// merging shard directories). samples.csv and meta.json are written atomically.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::ocp {

/// Any unusable dataset config, grid, directory or partial file.
class DatasetError : public Error {
 public:
  using Error::Error;
};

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

/// A seeded random evaluation set: tasks drawn uniformly from the training ranges (inside; off
/// the grid almost surely) or from the ranges widened by `margin` / `tf_margin` on each side with
/// at least one start or goal coordinate outside its training range (outside); the same
/// requirements, joint limits and reachability apply.
struct EvaluationSetConfig {
  int count = 0;
  unsigned seed = 0;
  double margin = 0.0;     ///< added on both sides of every coordinate range (rad or m)
  double tf_margin = 0.0;  ///< added on both sides of the tf range (s)
  bool outside = false;
};

struct DatasetConfig {
  std::string system;  ///< name used in reports, e.g. "pendulum"
  std::string robot;   ///< shipped robot name or URDF path (relative to the config file)
  double sample_rate_hz = 100.0;
  GridAxis tf;
  bool cartesian = false;
  std::vector<GridAxis> start, goal;  ///< per joint, or x, y, z when cartesian
  std::string ik_branch;              ///< cartesian: UR IK branch name (ur_kinematics.h)
  std::string ur_geometry = "ur5e";   ///< cartesian: DH geometry of the arm
  Eigen::Vector3d orientation_rpy = Eigen::Vector3d::Zero();  ///< cartesian: tool rpy in the root
  std::vector<Requirement> requirements;
  OracleOptions oracle;
  double max_terminal_position_error = 1e-4;  ///< rad; larger verification errors fail a task
  EvaluationSetConfig inside, outside;
  std::string source;  ///< the file it was read from (for messages)
  std::string text;    ///< the config file's exact text (hashed into meta.json)
};

/// Reads and validates a config (throws DatasetError naming the file and the problem).
DatasetConfig ReadDatasetConfig(const std::string& path);

/// The folder of the shipped dataset configs (SYSTEM.json): $ECOTRAJ_DATASETS_DIR if set, else the
/// installed share/ecotraj/datasets (experiments/datasets/ in the source tree).
std::string DatasetConfigDirectory();
DatasetConfig ParseDatasetConfig(const std::string& json_text, const std::string& source);

/// One task of the grid (or of an evaluation set), with its Cartesian positions when cartesian.
struct GridTask {
  int index = 0;
  Task task;
  Eigen::VectorXd start_coordinates, goal_coordinates;  ///< grid coordinates (joint or xyz)
};

struct GridExpansion {
  std::vector<GridTask> tasks;
  int pairs_considered = 0;          ///< start x goal x tf combinations before filtering
  int pairs_filtered = 0;            ///< removed by the requirements
  std::vector<std::string> skipped;  ///< unreachable or out-of-limit poses, with the reason
};

/// Expands the grid (deterministic order: tf, start, goal, each axis the slowest first).
GridExpansion ExpandGrid(const DatasetConfig& config, const dynamics::Robot& robot);

/// Draws an evaluation set (see EvaluationSetConfig).
GridExpansion DrawEvaluationSet(const DatasetConfig& config, const dynamics::Robot& robot,
                                const EvaluationSetConfig& set);

struct GenerateOptions {
  int threads = 1;
  int shard_index = 0;  ///< compute only tasks with index % shard_count == shard_index
  int shard_count = 1;
  /// Called after every finished trajectory with (done, total) of this run's share.
  std::function<void(int, int)> progress;
};

struct DatasetSummary {
  int trajectories = 0;  ///< written (successful)
  int samples = 0;
  int failed = 0;
  int computed = 0;       ///< solved in this run (the rest were resumed)
  bool complete = false;  ///< samples.csv and meta.json were written
  double wall_time_s = 0.0;
};

/// Generates the dataset of `tasks` into `out_dir` (see the file comment). Throws DatasetError
/// for an unusable directory, a directory holding another dataset, or invalid options.
DatasetSummary GenerateDataset(const DatasetConfig& config, const dynamics::Robot& robot,
                               const GridExpansion& tasks, const std::string& out_dir,
                               const GenerateOptions& options);

/// Copies the finished trajectories of shard directories into out_dir's partial store; then
/// GenerateDataset on out_dir assembles the files without recomputing anything.
void MergeShards(const std::vector<std::string>& shard_dirs, const std::string& out_dir);

}  // namespace ecotraj::ocp
