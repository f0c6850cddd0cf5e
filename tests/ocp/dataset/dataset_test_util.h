// Helpers shared by the dataset module's tests (tests/ocp/dataset/), on top of tests/common/
// (temporary directories and file bytes, the pendulum and SCARA configs, error checks): the
// shipped robots, a small UR5e config, our own enumeration of the grids, a pendulum reference
// dataset and the partial store's file names.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/generate.h"
#include "ecotraj/ocp/dataset/grid.h"
#include "tests/common/dataset_configs.h"
#include "tests/common/errors.h"
#include "tests/common/files.h"

namespace ecotraj::ocp::dataset_test {

namespace fs = std::filesystem;

constexpr double kPi = M_PI;

using test::ReadBytes;
using test::TempDir;
using test::WriteBytes;

// A shipped robot, loaded once per process.
inline const dynamics::Robot& RobotNamed(const std::string& name) {
  static std::map<std::string, dynamics::Robot> robots;
  auto it = robots.find(name);
  if (it == robots.end()) it = robots.emplace(name, dynamics::LoadRobot(name)).first;
  return it->second;
}

using test::kScaraDatasetConfig;
using test::PendulumConfigText;

// UR5e: a 2 x 2 x 2 Cartesian box (base_link), tool pointing down, branch righty-below-noflip.
inline std::string Ur5eConfigText(
    const std::string& start_x = R"({"range": [0.3, 0.5], "samples": 2})",
    const std::string& branch = "righty-below-noflip") {
  return R"({
  "format": "ecotraj-dataset-config",
  "version": 1,
  "system": "ur5e",
  "robot": "ur5e",
  "sample_rate_hz": 50,
  "tf_s": {"range": [2.5, 3.0], "samples": 2},
  "space": "cartesian",
  "ur_geometry": "ur5e",
  "ik_branch": ")" +
         branch + R"(",
  "orientation_rpy": ["pi", 0, 0],
  "start": [)" +
         start_x +
         R"(, {"range": [-0.5, 0.0], "samples": 2}, {"range": [0.0, 0.5], "samples": 2}],
  "goal": [{"range": [0.3, 0.5], "samples": 2}, {"range": [-0.5, 0.0], "samples": 2},
           {"range": [0.0, 0.5], "samples": 2}],
  "requirements": [
    {"type": "min_l1_delta", "value": 0.1},
    {"type": "increase", "index": 2, "value": 0.0}
  ],
  "evaluation": {
    "inside": {"count": 10, "seed": 301},
    "outside": {"count": 10, "seed": 302, "margin": 0.1, "tf_margin_s": 0.25}
  }
})";
}

// Our own enumeration of a grid: `samples` evenly spaced values, lo and hi included.
inline std::vector<double> Linspace(double lo, double hi, int samples) {
  std::vector<double> v;
  for (int k = 0; k < samples; ++k) {
    v.push_back(samples == 1 ? lo : lo + (hi - lo) * k / (samples - 1));
  }
  return v;
}

// The points of the product of `axes`, the first axis slowest.
inline std::vector<std::vector<double>> CartesianProduct(
    const std::vector<std::vector<double>>& axes) {
  std::vector<std::vector<double>> out(1);
  for (const auto& axis : axes) {
    std::vector<std::vector<double>> next;
    for (const auto& p : out) {
      for (double x : axis) {
        next.push_back(p);
        next.back().push_back(x);
      }
    }
    out.swap(next);
  }
  return out;
}

// a > b up to the requirements' relative tolerance (config.h).
inline bool Greater(double a, double b) {
  return a > b + 1e-9 * std::max({1.0, std::abs(a), std::abs(b)});
}

// A task as our enumeration expects it: grid coordinates and tf.
struct ExpectedTask {
  double tf;
  std::vector<double> q0, qf;
};

// Expected task lists in grid order (tf, start, goal; the first axis slowest).
inline std::vector<ExpectedTask> EnumerateGrid(
    const std::vector<double>& tfs, const std::vector<std::vector<double>>& start_axes,
    const std::vector<std::vector<double>>& goal_axes,
    const std::function<bool(const std::vector<double>&, const std::vector<double>&)>& keep) {
  std::vector<ExpectedTask> out;
  for (double tf : tfs) {
    for (const auto& s : CartesianProduct(start_axes)) {
      for (const auto& g : CartesianProduct(goal_axes)) {
        if (keep(s, g)) out.push_back({tf, s, g});
      }
    }
  }
  return out;
}

// The tasks of PendulumConfigText(samples, tf_hi) and of kScaraDatasetConfig, in grid order.
inline std::vector<ExpectedTask> ExpectedPendulumTasks(int samples, double tf_hi) {
  const std::vector<double> axis = Linspace(-kPi / 4, kPi / 4, samples);
  return EnumerateGrid({1.0, tf_hi}, {axis}, {axis}, [](const auto& s, const auto& g) {
    return Greater(std::abs(g[0]), std::abs(s[0])) && Greater(std::abs(g[0] - s[0]), kPi / 16);
  });
}

inline std::vector<ExpectedTask> ExpectedScaraTasks() {
  return EnumerateGrid(
      {2.5}, {{0.0}, Linspace(0, 3 * kPi / 4, 2)},
      {Linspace(0, kPi, 2), Linspace(0, 3 * kPi / 4, 2)},
      [](const auto& s, const auto& g) { return Greater(std::abs(g[1] - s[1]), 0); });
}

// Rows of a trajectory of tf s at `rate` Hz, both ends included.
inline int RowsPerTrajectory(double tf, double rate) {
  return static_cast<int>(std::ceil(tf * rate)) + 1;
}

// GenerateDataset of the config's grid.
inline DatasetSummary Generate(const DatasetConfig& config, const dynamics::Robot& robot,
                               const std::string& dir, int threads = 1, int shard_index = 0,
                               int shard_count = 1) {
  GenerateOptions options;
  options.threads = threads;
  options.shard_index = shard_index;
  options.shard_count = shard_count;
  return GenerateDataset(config, robot, ExpandGrid(config, robot), dir, options);
}

// The two files of a dataset directory, as bytes.
struct Files {
  std::string csv, meta;
};

inline Files ReadFiles(const std::string& dir) {
  return {ReadBytes((fs::path(dir) / "samples.csv").string()),
          ReadBytes((fs::path(dir) / "meta.json").string())};
}

inline void ExpectSameFiles(const Files& a, const Files& b) {
  EXPECT_FALSE(a.csv.empty());
  EXPECT_TRUE(a.csv == b.csv) << "samples.csv differs (" << a.csv.size() << " vs " << b.csv.size()
                              << " bytes)";
  EXPECT_TRUE(a.meta == b.meta) << "meta.json differs (" << a.meta.size() << " vs " << b.meta.size()
                                << " bytes)";
}

// The pendulum dataset (4 x 4 grid, 8 trajectories) from a fresh single-threaded run, computed
// once and kept in memory (its directory is removed right away).
inline const Files& PendulumReference() {
  static const Files files = [] {
    const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
    TempDir dir("reference");
    const DatasetSummary s = Generate(config, RobotNamed("pendulum"), dir.str());
    EXPECT_TRUE(s.complete);
    return ReadFiles(dir.str());
  }();
  return files;
}

// The partial store's trajectory files with extension `ext` (".json", ".csv"), sorted.
inline std::vector<std::string> PartialFiles(const std::string& dir, const std::string& ext) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(fs::path(dir) / ".partial")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("traj_", 0) == 0 && e.path().extension() == ext) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

// DIR/.partial/traj_NNNNNN.EXT
inline std::string PartialPath(const std::string& dir, int index, const std::string& ext) {
  char name[64];
  std::snprintf(name, sizeof name, "traj_%06d.%s", index, ext.c_str());
  return (fs::path(dir) / ".partial" / name).string();
}

// Runs f, which must throw a DatasetError whose message contains every fragment.
template <typename F>
void ExpectDatasetError(F&& f, const std::vector<std::string>& fragments) {
  test::ExpectErrorMentioning<DatasetError>(f, fragments, "DatasetError");
}

// `text` with the first `from` replaced by `to` (which must be there).
inline std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the config";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

}  // namespace ecotraj::ocp::dataset_test
