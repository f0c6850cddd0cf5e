// Loading a residual dataset (samples.csv + meta.json, ocp/dataset/samples_file.h and
// meta_file.h) for training, and splitting it.
//
// Inputs x = (xi, q0_1..q0_n, qf_1..qf_n, tf) per sample (d = 2n + 2 columns); targets: the
// residual r = q* - prior (residual models) or the optimal q* itself (naive models).
#pragma once

#include <Eigen/Core>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/dataset/samples_file.h"

namespace ecotraj::learning {

class LearningDataError : public Error {
 public:
  using Error::Error;
};

/// The robot files a dataset was generated from, as its meta.json records them (the URDF's and
/// the actuator file's HashBytes, ocp/dataset/identity.h). Both empty when unknown (a robot
/// loaded from strings, or a model file written before they were recorded).
struct RobotFileHashes {
  std::string urdf_hash, actuators_hash;
  bool known() const { return !urdf_hash.empty() || !actuators_hash.empty(); }
};

struct ResidualDataset {
  int nv = 0;                   ///< joints
  std::string system, robot;    ///< from meta.json
  RobotFileHashes robot_files;  ///< from meta.json's identity
  std::string hash;             ///< FNV-1a hash of samples.csv (identifies the data)
  Eigen::MatrixXd inputs;       ///< N x (2n + 2): xi, q0, qf, tf
  Eigen::MatrixXd residual;     ///< N x n
  Eigen::MatrixXd q;            ///< N x n: the optimum
  std::vector<int> trajectory;  ///< N: the `traj` column
  /// Per trajectory id, the OCP's saving over the cubic prior (meta.json's prior_energy_j -
  /// energy_j, J) of the trajectories that have rows; empty when unknown (rows not loaded from
  /// a dataset directory). The NN trainer's energy term normalises by it (nn_trainer.h).
  std::map<int, double> saving_j;

  int size() const { return static_cast<int>(inputs.rows()); }
  /// Rows `rows` of this dataset (same metadata).
  ResidualDataset Subset(const std::vector<int>& rows) const;
};

/// Reads DIR/samples.csv and DIR/meta.json; validates the header, sizes and finiteness. Throws
/// LearningDataError naming the file (and the line) for anything unusable.
ResidualDataset LoadResidualDataset(const std::string& dir);

/// The training view of dataset rows: inputs, residual, q and trajectory ids (nv from the rows;
/// system, robot and hash left empty).
ResidualDataset ToResidualDataset(const ocp::SampleRows& rows);

/// Back to dataset rows, e.g. for the data hash's text (ocp::HashText). A ResidualDataset does
/// not hold t and prior: they are derived as t = xi tf and prior = q - residual.
ocp::SampleRows ToSampleRows(const ResidualDataset& data);

/// Seeded split into train and test row indices: by sample (`test_fraction` of the rows, the
/// paper's 80/20 split), or by trajectory (whole trajectories go to test), so the test error
/// measures generalisation to new tasks.
struct Split {
  std::vector<int> train, test;
};
Split SplitBySample(int rows, double test_fraction, unsigned seed);
Split SplitByTrajectory(const std::vector<int>& trajectory, double test_fraction, unsigned seed);

}  // namespace ecotraj::learning
