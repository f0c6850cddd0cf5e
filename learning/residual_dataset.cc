#include "ecotraj/learning/residual_dataset.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>

#include "ecotraj/ocp/dataset/dataset_error.h"
#include "ecotraj/ocp/dataset/meta_file.h"

namespace ecotraj::learning {

ResidualDataset ResidualDataset::Subset(const std::vector<int>& rows) const {
  ResidualDataset out;
  out.nv = nv;
  out.system = system;
  out.robot = robot;
  out.robot_files = robot_files;
  out.hash = hash;
  for (int row : rows) {
    const auto it = saving_j.find(trajectory[row]);
    if (it != saving_j.end()) out.saving_j.insert(*it);
  }
  out.inputs.resize(rows.size(), inputs.cols());
  out.residual.resize(rows.size(), residual.cols());
  out.q.resize(rows.size(), q.cols());
  out.trajectory.resize(rows.size());
  for (size_t k = 0; k < rows.size(); ++k) {
    out.inputs.row(k) = inputs.row(rows[k]);
    out.residual.row(k) = residual.row(rows[k]);
    out.q.row(k) = q.row(rows[k]);
    out.trajectory[k] = trajectory[rows[k]];
  }
  return out;
}

ResidualDataset LoadResidualDataset(const std::string& dir) {
  try {
    const ocp::DatasetMeta meta = ocp::ReadMetaFile(ocp::MetaFilePath(dir));
    const ocp::SamplesFile file =
        ocp::ReadSamplesFile(ocp::SamplesFilePath(dir), static_cast<int>(meta.joints.size()));
    ResidualDataset data = ToResidualDataset(file.rows);
    data.system = meta.system;
    data.robot = meta.robot;
    data.robot_files = {meta.identity.urdf_hash, meta.identity.actuators_hash};
    data.hash = file.hash;
    for (const ocp::TrajectoryRecord& r : meta.records) {
      if (r.ok() && r.samples > 0) data.saving_j[r.traj] = r.prior_energy_j - r.energy_j;
    }
    return data;
  } catch (const ocp::DatasetError& e) {
    throw LearningDataError(e.what());
  }
}

ResidualDataset ToResidualDataset(const ocp::SampleRows& rows) {
  const int n = rows.nv, count = rows.size();
  ResidualDataset data;
  data.nv = n;
  data.inputs.resize(count, 2 * n + 2);
  data.inputs.col(0) = rows.xi;
  data.inputs.middleCols(1, n) = rows.q0;
  data.inputs.middleCols(1 + n, n) = rows.qf;
  data.inputs.col(2 * n + 1) = rows.tf;
  data.residual = rows.residual;
  data.q = rows.q;
  data.trajectory = rows.traj;
  return data;
}

ocp::SampleRows ToSampleRows(const ResidualDataset& data) {
  const int n = data.nv;
  ocp::SampleRows rows;
  rows.Resize(data.size(), n);
  if (data.size() == 0) return rows;
  rows.traj = data.trajectory;
  rows.xi = data.inputs.col(0);
  rows.q0 = data.inputs.middleCols(1, n);
  rows.qf = data.inputs.middleCols(1 + n, n);
  rows.tf = data.inputs.col(2 * n + 1);
  rows.t = rows.xi.cwiseProduct(rows.tf);
  rows.q = data.q;
  rows.residual = data.residual;
  rows.prior = data.q - data.residual;
  return rows;
}

Split SplitBySample(int rows, double test_fraction, unsigned seed) {
  std::vector<int> order(rows);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  const int test = static_cast<int>(std::round(test_fraction * rows));
  Split split;
  split.test.assign(order.begin(), order.begin() + test);
  split.train.assign(order.begin() + test, order.end());
  std::sort(split.test.begin(), split.test.end());
  std::sort(split.train.begin(), split.train.end());
  return split;
}

Split SplitByTrajectory(const std::vector<int>& trajectory, double test_fraction, unsigned seed) {
  std::vector<int> ids = trajectory;
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::mt19937 rng(seed);
  std::shuffle(ids.begin(), ids.end(), rng);
  const int test = static_cast<int>(std::round(test_fraction * ids.size()));
  const std::set<int> test_ids(ids.begin(), ids.begin() + test);
  Split split;
  for (int k = 0; k < static_cast<int>(trajectory.size()); ++k) {
    (test_ids.count(trajectory[k]) ? split.test : split.train).push_back(k);
  }
  return split;
}

}  // namespace ecotraj::learning
