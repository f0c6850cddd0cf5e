// Datasets of optimal trajectories (ocp/dataset.h): small grids end to end with every samples.csv
// row checked against the cubic prior, byte-identical files for any number of threads, resume
// after an interruption, shards merged into the whole, corrupted partial files, the UR5e
// Cartesian grid through our forward kinematics, bad input, and the evaluation sets.
#include "ecotraj/ocp/dataset.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/dynamics/ur_kinematics.h"
#include "tests/common/dataset_configs.h"
#include "tests/common/files.h"
#include "tests/common/tables.h"

namespace ecotraj::ocp {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// ---- helpers --------------------------------------------------------------------------------

using test::ReadBytes;
using test::TempDir;
using test::WriteBytes;

const dynamics::Robot& RobotNamed(const std::string& name) {
  static std::map<std::string, dynamics::Robot> robots;
  auto it = robots.find(name);
  if (it == robots.end()) it = robots.emplace(name, dynamics::LoadRobot(name)).first;
  return it->second;
}

constexpr double kPi = M_PI;

using test::PendulumConfigText;
const char* const kScaraConfig = test::kScaraDatasetConfig;

// UR5e: a 2 x 2 x 2 Cartesian box (base_link), tool pointing down, branch righty-below-noflip.
std::string Ur5eConfigText(const std::string& start_x = R"({"range": [0.3, 0.5], "samples": 2})",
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
std::vector<double> Linspace(double lo, double hi, int samples) {
  std::vector<double> v;
  for (int k = 0; k < samples; ++k) {
    v.push_back(samples == 1 ? lo : lo + (hi - lo) * k / (samples - 1));
  }
  return v;
}

std::vector<std::vector<double>> CartesianProduct(const std::vector<std::vector<double>>& axes) {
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

bool Greater(double a, double b) {
  return a > b + 1e-9 * std::max({1.0, std::abs(a), std::abs(b)});
}

struct ExpectedTask {
  double tf;
  std::vector<double> q0, qf;
};

// Expected task lists in grid order (tf, start, goal; the first axis slowest).
std::vector<ExpectedTask> EnumerateGrid(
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

std::vector<ExpectedTask> ExpectedPendulumTasks(int samples, double tf_hi) {
  const std::vector<double> axis = Linspace(-kPi / 4, kPi / 4, samples);
  return EnumerateGrid({1.0, tf_hi}, {axis}, {axis}, [](const auto& s, const auto& g) {
    return Greater(std::abs(g[0]), std::abs(s[0])) && Greater(std::abs(g[0] - s[0]), kPi / 16);
  });
}

std::vector<ExpectedTask> ExpectedScaraTasks() {
  return EnumerateGrid(
      {2.5}, {{0.0}, Linspace(0, 3 * kPi / 4, 2)},
      {Linspace(0, kPi, 2), Linspace(0, 3 * kPi / 4, 2)},
      [](const auto& s, const auto& g) { return Greater(std::abs(g[1] - s[1]), 0); });
}

int RowsPerTrajectory(double tf, double rate) { return static_cast<int>(std::ceil(tf * rate)) + 1; }

// samples.csv: header names and rows of fields parsed as doubles, a newline at the end.
test::NumericTable ReadCsv(const std::string& bytes) {
  EXPECT_FALSE(bytes.empty());
  EXPECT_TRUE(!bytes.empty() && bytes.back() == '\n') << "samples.csv does not end with a newline";
  return test::ToNumbers(test::ParseCsv(bytes));
}

std::string ExpectedHeader(int n) {
  std::string h = "traj,xi,t,tf";
  for (const char* name : {"q0", "qf", "q", "prior", "residual"}) {
    for (int i = 1; i <= n; ++i) h += std::string(",") + name + "_" + std::to_string(i);
  }
  return h;
}

uint64_t Bits(double x) {
  uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

DatasetSummary Generate(const DatasetConfig& config, const dynamics::Robot& robot,
                        const std::string& dir, int threads = 1, int shard_index = 0,
                        int shard_count = 1) {
  GenerateOptions options;
  options.threads = threads;
  options.shard_index = shard_index;
  options.shard_count = shard_count;
  return GenerateDataset(config, robot, ExpandGrid(config, robot), dir, options);
}

struct Files {
  std::string csv, meta;
};

Files ReadFiles(const std::string& dir) {
  return {ReadBytes((fs::path(dir) / "samples.csv").string()),
          ReadBytes((fs::path(dir) / "meta.json").string())};
}

void ExpectSameFiles(const Files& a, const Files& b) {
  EXPECT_FALSE(a.csv.empty());
  EXPECT_TRUE(a.csv == b.csv) << "samples.csv differs (" << a.csv.size() << " vs " << b.csv.size()
                              << " bytes)";
  EXPECT_TRUE(a.meta == b.meta) << "meta.json differs (" << a.meta.size() << " vs " << b.meta.size()
                                << " bytes)";
}

// The pendulum dataset (4 x 4 grid, 8 trajectories) from a fresh single-threaded run, computed
// once and kept in memory (its directory is removed right away).
const Files& PendulumReference() {
  static const Files files = [] {
    const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
    TempDir dir("reference");
    const DatasetSummary s = Generate(config, RobotNamed("pendulum"), dir.str());
    EXPECT_TRUE(s.complete);
    return ReadFiles(dir.str());
  }();
  return files;
}

std::vector<std::string> PartialFiles(const std::string& dir, const std::string& ext) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(fs::path(dir) / ".partial")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("traj_", 0) == 0 && e.path().extension() == ext) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string PartialPath(const std::string& dir, int index, const std::string& ext) {
  char name[64];
  std::snprintf(name, sizeof name, "traj_%06d.%s", index, ext.c_str());
  return (fs::path(dir) / ".partial" / name).string();
}

// Every check of samples.csv and meta.json against the expected tasks (in grid order).
void CheckDataset(const std::string& dir, const DatasetSummary& summary, int n, double rate,
                  const std::vector<ExpectedTask>& expected) {
  int expected_samples = 0;
  for (const ExpectedTask& t : expected) expected_samples += RowsPerTrajectory(t.tf, rate);
  const int expected_trajectories = static_cast<int>(expected.size());

  EXPECT_TRUE(summary.complete);
  EXPECT_EQ(summary.failed, 0);
  EXPECT_EQ(summary.trajectories, expected_trajectories);
  EXPECT_EQ(summary.samples, expected_samples);
  EXPECT_EQ(summary.computed, expected_trajectories);
  EXPECT_FALSE(fs::exists(fs::path(dir) / ".partial")) << "the partial store is left behind";

  const Json meta = Json::parse(ReadBytes((fs::path(dir) / "meta.json").string()));
  EXPECT_EQ(meta["counts"]["trajectories"].get<int>(), expected_trajectories);
  EXPECT_EQ(meta["counts"]["samples"].get<int>(), expected_samples);
  EXPECT_EQ(meta["counts"]["failed"].get<int>(), 0);
  EXPECT_EQ(meta["trajectories"].size(), expected.size());
  EXPECT_TRUE(meta["failures"].empty());

  const std::string bytes = ReadBytes((fs::path(dir) / "samples.csv").string());
  ASSERT_EQ(bytes.substr(0, bytes.find('\n')), ExpectedHeader(n));
  const test::NumericTable csv = ReadCsv(bytes);
  ASSERT_EQ(static_cast<int>(csv.header.size()), 4 + 5 * n);
  ASSERT_EQ(static_cast<int>(csv.rows.size()), expected_samples);

  const int kQ0 = 4, kQf = 4 + n, kQ = 4 + 2 * n, kPrior = 4 + 3 * n, kResidual = 4 + 4 * n;
  size_t row = 0;
  for (int traj = 0; traj < expected_trajectories; ++traj) {
    SCOPED_TRACE(testing::Message() << "trajectory " << traj);
    const ExpectedTask& task = expected[traj];
    const int rows = RowsPerTrajectory(task.tf, rate);
    double previous_t = -1.0;
    for (int k = 0; k < rows; ++k, ++row) {
      ASSERT_LT(row, csv.rows.size());
      const std::vector<double>& r = csv.rows[row];
      ASSERT_EQ(r[0], traj) << "row " << row << " belongs to another trajectory";
      const double xi = r[1], t = r[2], tf = r[3];
      EXPECT_NEAR(tf, task.tf, 1e-12);
      EXPECT_NEAR(t, xi * tf, 1e-12) << "row " << row;
      EXPECT_GT(t, previous_t) << "row " << row;
      previous_t = t;
      if (k == 0) {
        EXPECT_EQ(xi, 0.0);
        EXPECT_EQ(t, 0.0);
      }
      if (k == rows - 1) {
        EXPECT_EQ(xi, 1.0);
        EXPECT_EQ(t, tf);
      }
      const double blend = 3 * xi * xi - 2 * xi * xi * xi;
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(r[kQ0 + i], task.q0[i], 1e-12);
        EXPECT_NEAR(r[kQf + i], task.qf[i], 1e-12);
        const double q0 = r[kQ0 + i], qf = r[kQf + i];
        const double q = r[kQ + i], prior = r[kPrior + i], residual = r[kResidual + i];
        EXPECT_NEAR(prior, q0 + (qf - q0) * blend, 1e-12) << "row " << row << " joint " << i;
        EXPECT_EQ(Bits(prior + residual), Bits(q))
            << "row " << row << " joint " << i << ": " << prior << " + " << residual << " != " << q;
        if (xi == 0.0 || xi == 1.0) {
          EXPECT_EQ(residual, 0.0) << "row " << row << " joint " << i << " xi " << xi;
        }
      }
    }
  }
  EXPECT_EQ(row, csv.rows.size());
}

template <typename F>
void ExpectDatasetError(F&& f, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no DatasetError";
  } catch (const DatasetError& e) {
    const std::string message = e.what();
    for (const std::string& fragment : fragments) {
      EXPECT_NE(message.find(fragment), std::string::npos)
          << "message '" << message << "' does not mention '" << fragment << "'";
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a DatasetError: " << e.what();
  }
}

// ---- 1. small grids end to end ----------------------------------------------------------------

TEST(Dataset, PendulumSmallGridEndToEnd) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  const std::vector<ExpectedTask> expected = ExpectedPendulumTasks(4, 1.33);
  // The paper's pendulum grid: q0 in {-pi/12, pi/12} each with qf in {-pi/4, pi/4}, per tf.
  ASSERT_EQ(expected.size(), 8u);
  const GridExpansion grid = ExpandGrid(config, robot);
  EXPECT_EQ(grid.pairs_considered, 2 * 4 * 4);
  EXPECT_EQ(grid.pairs_filtered, 2 * 4 * 4 - 8);
  EXPECT_TRUE(grid.skipped.empty());
  TempDir dir("pendulum");
  GenerateOptions options;
  const DatasetSummary summary = GenerateDataset(config, robot, grid, dir.str(), options);
  // 4 x (ceil(20.0) + 1) + 4 x (ceil(26.6) + 1) samples.
  EXPECT_EQ(summary.samples, 4 * 21 + 4 * 28);
  CheckDataset(dir.str(), summary, 1, 20.0, expected);
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());
}

TEST(Dataset, ScaraSmallGridEndToEnd) {
  const DatasetConfig config = ParseDatasetConfig(kScaraConfig, "scara-test.json");
  const dynamics::Robot& robot = RobotNamed("scara");
  const std::vector<ExpectedTask> expected = ExpectedScaraTasks();
  ASSERT_EQ(expected.size(), 4u);
  TempDir dir("scara");
  const DatasetSummary summary = Generate(config, robot, dir.str());
  EXPECT_EQ(summary.samples, 4 * 51);
  CheckDataset(dir.str(), summary, 2, 20.0, expected);
}

// ---- 2. threads -------------------------------------------------------------------------------

TEST(Dataset, SameBytesWithOneAndTwoThreads) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  TempDir dir("threads");
  const DatasetSummary s = Generate(config, RobotNamed("pendulum"), dir.str(), /*threads=*/2);
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.computed, 8);
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());  // the reference: 1 thread

  const DatasetConfig scara = ParseDatasetConfig(kScaraConfig, "scara-test.json");
  TempDir one("scara1"), two("scara2");
  Generate(scara, RobotNamed("scara"), one.str(), 1);
  Generate(scara, RobotNamed("scara"), two.str(), 2);
  ExpectSameFiles(ReadFiles(one.str()), ReadFiles(two.str()));
}

// ---- 3. resume --------------------------------------------------------------------------------

TEST(Dataset, ResumesAfterAnInterruption) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  TempDir dir("resume");
  // "Interrupted" after half of the work: shard 0/2 computes trajectories 0, 2, 4, 6.
  const DatasetSummary partial = Generate(config, robot, dir.str(), 1, 0, 2);
  EXPECT_FALSE(partial.complete);
  EXPECT_EQ(partial.computed, 4);
  EXPECT_FALSE(fs::exists(dir / "samples.csv"));
  EXPECT_FALSE(fs::exists(dir / "meta.json"));
  EXPECT_EQ(PartialFiles(dir.str(), ".json"),
            (std::vector<std::string>{"traj_000000.json", "traj_000002.json", "traj_000004.json",
                                      "traj_000006.json"}));
  const DatasetSummary rest = Generate(config, robot, dir.str(), 2);
  EXPECT_TRUE(rest.complete);
  EXPECT_EQ(rest.computed, 4) << "only the remaining trajectories are computed";
  EXPECT_EQ(rest.trajectories, 8);
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());
  // Running again on a finished directory computes nothing and leaves the files as they are.
  const DatasetSummary again = Generate(config, robot, dir.str());
  EXPECT_TRUE(again.complete);
  EXPECT_EQ(again.computed, 0);
  EXPECT_EQ(again.trajectories, 8);
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());
}

TEST(Dataset, ResumesAfterAKillMidRun) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  TempDir dir("kill");
  ASSERT_FALSE(Generate(config, robot, dir.str(), 1, 0, 2).complete);
  // kill -9 between a trajectory's rows and its entry (rows present, no entry) ...
  ASSERT_TRUE(fs::remove(PartialPath(dir.str(), 2, "json")));
  // ... and before anything of a trajectory was written, in the middle of an atomic write (only
  // the temporary file exists).
  ASSERT_TRUE(fs::remove(PartialPath(dir.str(), 4, "json")));
  ASSERT_TRUE(fs::remove(PartialPath(dir.str(), 4, "csv")));
  WriteBytes(dir / ".partial/.traj_000004.csv.tmp.99999", "0,0,0,1.0,-0.26");
  const DatasetSummary rest = Generate(config, robot, dir.str());
  EXPECT_TRUE(rest.complete);
  EXPECT_EQ(rest.computed, 4 + 2) << "the 4 of the other shard and the 2 lost ones";
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());
}

// ---- 4. shards --------------------------------------------------------------------------------

TEST(Dataset, ShardsMergedGiveTheWhole) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  TempDir d0("shard0"), d1("shard1"), d2("shard2"), merged("merged");
  const int expected_computed[3] = {3, 3, 2};  // indices 0,3,6 / 1,4,7 / 2,5
  int total = 0;
  for (int i = 0; i < 3; ++i) {
    const TempDir& d = i == 0 ? d0 : i == 1 ? d1 : d2;
    const DatasetSummary s = Generate(config, robot, d.str(), 1, i, 3);
    EXPECT_FALSE(s.complete) << "shard " << i;
    EXPECT_EQ(s.computed, expected_computed[i]) << "shard " << i;
    EXPECT_FALSE(fs::exists(d / "samples.csv"));
    total += s.computed;
  }
  EXPECT_EQ(total, 8);
  MergeShards({d0.str(), d1.str(), d2.str()}, merged.str());
  const DatasetSummary s = Generate(config, robot, merged.str(), 2);
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.computed, 0) << "the merge holds every trajectory";
  EXPECT_EQ(s.trajectories, 8);
  ExpectSameFiles(ReadFiles(merged.str()), PendulumReference());
}

// ---- 5. corrupted partial files ---------------------------------------------------------------

TEST(Dataset, CorruptedPartialFilesAreReportedAndRecomputed) {
  const DatasetConfig config = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  const dynamics::Robot& robot = RobotNamed("pendulum");
  TempDir dir("corrupt");
  ASSERT_FALSE(Generate(config, robot, dir.str(), 1, 0, 2).complete);  // 0, 2, 4, 6
  WriteBytes(PartialPath(dir.str(), 0, "json"), "{\"traj\": 0, \"ok\": tru garbage");
  const std::string rows = ReadBytes(PartialPath(dir.str(), 2, "csv"));
  ASSERT_GT(rows.size(), 100u);
  WriteBytes(PartialPath(dir.str(), 2, "csv"), rows.substr(0, rows.size() / 2));
  testing::internal::CaptureStderr();
  DatasetSummary s;
  try {
    s = Generate(config, robot, dir.str());
  } catch (...) {
    testing::internal::GetCapturedStderr();
    throw;
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("warning"), std::string::npos) << err;
  EXPECT_NE(err.find("trajectory 0 "), std::string::npos) << err;
  EXPECT_NE(err.find("trajectory 2 "), std::string::npos) << err;
  EXPECT_NE(err.find("corrupted"), std::string::npos) << err;
  EXPECT_EQ(err.find("trajectory 4 "), std::string::npos) << err;
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.computed, 4 + 2) << "the other shard and the 2 corrupted ones";
  ExpectSameFiles(ReadFiles(dir.str()), PendulumReference());
}

// ---- 6. UR5e Cartesian grid -------------------------------------------------------------------

double Wrap(double a) { return std::remainder(a, 2 * kPi); }

TEST(Dataset, Ur5eCartesianGridReachesItsTargets) {
  const DatasetConfig config = ParseDatasetConfig(Ur5eConfigText(), "ur5e-test.json");
  const dynamics::Robot& robot = RobotNamed("ur5e");
  ASSERT_EQ(robot.model.nv(), 6);
  const GridExpansion grid = ExpandGrid(config, robot);
  EXPECT_TRUE(grid.skipped.empty());
  const std::vector<double> x = Linspace(0.3, 0.5, 2), y = Linspace(-0.5, 0.0, 2),
                            z = Linspace(0.0, 0.5, 2);
  const std::vector<ExpectedTask> expected =
      EnumerateGrid({2.5, 3.0}, {x, y, z}, {x, y, z}, [](const auto& s, const auto& g) {
        double l1 = 0;
        for (int i = 0; i < 3; ++i) l1 += std::abs(g[i] - s[i]);
        return Greater(l1, 0.1) && Greater(g[2] - s[2], 0.0);
      });
  ASSERT_EQ(grid.tasks.size(), expected.size());
  EXPECT_EQ(grid.pairs_considered, 2 * 8 * 8);

  Eigen::Matrix3d down;  // rpy (pi, 0, 0): x stays, y and z flip
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const dynamics::UrGeometry geometry = dynamics::UrGeometry::Ur5e();
  dynamics::Data data(robot.model);
  for (size_t k = 0; k < grid.tasks.size(); ++k) {
    const GridTask& t = grid.tasks[k];
    SCOPED_TRACE(testing::Message() << "task " << k);
    EXPECT_EQ(t.index, static_cast<int>(k));
    EXPECT_EQ(t.task.tf, expected[k].tf);
    for (int side = 0; side < 2; ++side) {
      const Eigen::VectorXd& q = side == 0 ? t.task.q0 : t.task.qf;
      const Eigen::VectorXd& target = side == 0 ? t.start_coordinates : t.goal_coordinates;
      const std::vector<double>& grid_point = side == 0 ? expected[k].q0 : expected[k].qf;
      ASSERT_EQ(q.size(), 6);
      ASSERT_EQ(target.size(), 3);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(target(i), grid_point[i], 1e-12);
      dynamics::ForwardKinematics(robot.model, data, q);
      const Eigen::Isometry3d pose = dynamics::ToolPose(robot.model, data);
      EXPECT_LT((pose.translation() - target).cwiseAbs().maxCoeff(), 1e-9)
          << (side == 0 ? "q0" : "qf") << " reaches " << pose.translation().transpose()
          << " instead of " << target.transpose();
      EXPECT_LT((pose.linear() - down).cwiseAbs().maxCoeff(), 1e-9)
          << (side == 0 ? "q0" : "qf") << " orientation\n"
          << pose.linear();
      for (int i = 0; i < 6; ++i) {
        EXPECT_GE(q(i), robot.model.limits[i].lower);
        EXPECT_LE(q(i), robot.model.limits[i].upper);
      }
      // Branch right-down-noflip (== righty-below-noflip), by the sign conventions of
      // ur_kinematics.h: theta3 < 0, theta5 >= 0, theta1 = atan2(p5y, p5x) + pi/2 - acos(d4 / r)
      // with p5 the wrist centre in the DH base frame.
      EXPECT_LT(q(2), 0.0) << "elbow not down";
      EXPECT_GE(q(4), 0.0) << "wrist flipped";
      const Eigen::Isometry3d dh = dynamics::UrForwardKinematics(geometry, q.head<6>());
      const Eigen::Vector3d p5 = dh.translation() - geometry.d6 * dh.linear().col(2);
      const double r = std::hypot(p5.x(), p5.y());
      const double acos1 = std::acos(geometry.d4 / r);
      const double base = std::atan2(p5.y(), p5.x()) + kPi / 2;
      EXPECT_NEAR(Wrap(q(0) - (base - acos1)), 0.0, 1e-9) << "shoulder not right";
      EXPECT_GT(std::abs(Wrap(q(0) - (base + acos1))), 1e-3) << "shoulder ambiguous";
    }
  }
}

TEST(Dataset, Ur5eUnreachablePoseIsSkipped) {
  // Start x in {0.4, 2.0} m: the poses at x = 2.0 are out of reach (UR5e reach ~0.85 m).
  const DatasetConfig config = ParseDatasetConfig(
      Ur5eConfigText(R"({"range": [0.4, 2.0], "samples": 2})"), "ur5e-unreachable.json");
  const dynamics::Robot& robot = RobotNamed("ur5e");
  const GridExpansion grid = ExpandGrid(config, robot);
  // The 4 start poses at x = 2.0 (y, z on a 2 x 2 grid) are skipped, each with its reason.
  ASSERT_EQ(grid.skipped.size(), 4u);
  for (const std::string& why : grid.skipped) {
    EXPECT_NE(why.find("start"), std::string::npos) << why;
    EXPECT_NE(why.find("unreachable"), std::string::npos) << why;
    EXPECT_NE(why.find("2 "), std::string::npos) << why;  // the x coordinate, "(2 ..."
  }
  const std::vector<double> y = Linspace(-0.5, 0.0, 2), z = Linspace(0.0, 0.5, 2),
                            x = Linspace(0.3, 0.5, 2);
  const std::vector<ExpectedTask> expected =
      EnumerateGrid({2.5, 3.0}, {{0.4}, y, z}, {x, y, z}, [](const auto& s, const auto& g) {
        double l1 = 0;
        for (int i = 0; i < 3; ++i) l1 += std::abs(g[i] - s[i]);
        return Greater(l1, 0.1) && Greater(g[2] - s[2], 0.0);
      });
  EXPECT_EQ(grid.tasks.size(), expected.size());
  for (const GridTask& t : grid.tasks) EXPECT_EQ(t.start_coordinates(0), 0.4);
}

// ---- 7. bad input -----------------------------------------------------------------------------

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the config";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(Dataset, BadInputIsRefusedWithAMessage) {
  const std::string good = PendulumConfigText(3);
  const dynamics::Robot& pendulum = RobotNamed("pendulum");
  ASSERT_NO_THROW(ParseDatasetConfig(good, "good.json"));

  ExpectDatasetError([&] { ParseDatasetConfig(good.substr(0, good.size() / 2), "bad.json"); },
                     {"bad.json", "not valid JSON"});
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(Replace(good, "ecotraj-dataset-config", "ecotraj-actuators"),
                           "bad.json");
      },
      {"bad.json", "\"format\""});
  // Requirements that no pair satisfies.
  ExpectDatasetError(
      [&] {
        const DatasetConfig c = ParseDatasetConfig(
            Replace(good, R"("value": "pi/16")", R"("value": 10)"), "empty.json");
        ExpandGrid(c, pendulum);
      },
      {"empty.json", "no task", "18 pairs", "18 removed"});
  // Start with 1 axis, goal with 2.
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(
            Replace(
                good, R"("goal": [{"range": ["-pi/4", "pi/4"], "samples": 3}])",
                R"("goal": [{"range": ["-pi/4", "pi/4"], "samples": 3}, {"range": [0, 1], "samples": 2}])"),
            "axes.json");
      },
      {"axes.json", "start has 1 axes", "goal has 2"});
  // A 2-axis joint grid for the 1-joint pendulum.
  ExpectDatasetError(
      [&] { ExpandGrid(ParseDatasetConfig(kScaraConfig, "scara-on-pendulum.json"), pendulum); },
      {"scara-on-pendulum.json", "2 axes", "1 joints"});
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(
            Ur5eConfigText(R"({"range": [0.3, 0.5], "samples": 2})", "sideways-below-noflip"),
            "branch.json");
      },
      {"branch.json", "unknown IK branch", "sideways-below-noflip"});
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(Replace(good, R"("type": "abs_goal_greater")", R"("type": "bigger")"),
                           "requirement.json");
      },
      {"requirement.json", "bigger", "no known \"type\""});

  // Unwritable output directories: below a regular file, and in /proc.
  const DatasetConfig config = ParseDatasetConfig(good, "good.json");
  const GridExpansion grid = ExpandGrid(config, pendulum);
  ASSERT_EQ(grid.tasks.size(), 4u);  // q0 = 0 with qf = -pi/4, pi/4, per tf
  TempDir tmp("unwritable");
  WriteBytes(tmp / "file", "not a directory");
  for (const std::string& out : {tmp / "file/dataset", std::string("/proc/ecotraj_dataset_test")}) {
    ExpectDatasetError([&] { GenerateDataset(config, pendulum, grid, out, GenerateOptions{}); },
                       {"cannot create output directory", out});
  }
  // Invalid options.
  GenerateOptions bad_shard;
  bad_shard.shard_index = 2;
  bad_shard.shard_count = 2;
  ExpectDatasetError([&] { GenerateDataset(config, pendulum, grid, tmp / "x", bad_shard); },
                     {"shard"});

  // A directory holding another dataset (finished, or a partial run) is refused and untouched.
  const DatasetConfig other = ParseDatasetConfig(PendulumConfigText(3, "1.2"), "other.json");
  TempDir dir("another");
  ASSERT_TRUE(Generate(config, pendulum, dir.str()).complete);
  const Files before = ReadFiles(dir.str());
  ExpectDatasetError([&] { Generate(other, pendulum, dir.str()); }, {dir.str(), "another dataset"});
  ExpectSameFiles(ReadFiles(dir.str()), before);
  EXPECT_FALSE(fs::exists(dir / ".partial"));

  TempDir partial("another_partial");
  ASSERT_FALSE(Generate(config, pendulum, partial.str(), 1, 0, 2).complete);
  const std::string manifest = ReadBytes(partial / ".partial/manifest.json");
  const std::vector<std::string> entries = PartialFiles(partial.str(), ".json");
  ExpectDatasetError([&] { Generate(other, pendulum, partial.str()); },
                     {partial.str(), "partial run of another dataset"});
  EXPECT_EQ(ReadBytes(partial / ".partial/manifest.json"), manifest);
  EXPECT_EQ(PartialFiles(partial.str(), ".json"), entries);
  EXPECT_FALSE(fs::exists(partial / "samples.csv"));
}

// ---- 8. evaluation sets -----------------------------------------------------------------------

bool OnAxis(double x, const std::vector<double>& values) {
  for (double v : values) {
    if (std::abs(x - v) < 1e-12) return true;
  }
  return false;
}

void ExpectEqualSets(const GridExpansion& a, const GridExpansion& b) {
  ASSERT_EQ(a.tasks.size(), b.tasks.size());
  for (size_t k = 0; k < a.tasks.size(); ++k) {
    EXPECT_EQ(a.tasks[k].task.tf, b.tasks[k].task.tf);
    EXPECT_EQ(a.tasks[k].task.q0, b.tasks[k].task.q0);
    EXPECT_EQ(a.tasks[k].task.qf, b.tasks[k].task.qf);
    EXPECT_EQ(a.tasks[k].start_coordinates, b.tasks[k].start_coordinates);
    EXPECT_EQ(a.tasks[k].goal_coordinates, b.tasks[k].goal_coordinates);
  }
}

bool SameSets(const GridExpansion& a, const GridExpansion& b) {
  if (a.tasks.size() != b.tasks.size()) return false;
  for (size_t k = 0; k < a.tasks.size(); ++k) {
    if (a.tasks[k].task.tf != b.tasks[k].task.tf || a.tasks[k].task.q0 != b.tasks[k].task.q0 ||
        a.tasks[k].task.qf != b.tasks[k].task.qf) {
      return false;
    }
  }
  return true;
}

// Checks an evaluation set of `config` against the training ranges.
void CheckEvaluationSet(const DatasetConfig& config, const dynamics::Robot& robot,
                        const EvaluationSetConfig& set, const GridExpansion& drawn) {
  ASSERT_EQ(static_cast<int>(drawn.tasks.size()), set.count);
  const size_t dims = config.start.size();
  for (size_t k = 0; k < drawn.tasks.size(); ++k) {
    SCOPED_TRACE(testing::Message() << (set.outside ? "outside" : "inside") << " task " << k);
    const GridTask& t = drawn.tasks[k];
    EXPECT_EQ(t.index, static_cast<int>(k));
    ASSERT_EQ(static_cast<size_t>(t.start_coordinates.size()), dims);
    ASSERT_EQ(static_cast<size_t>(t.goal_coordinates.size()), dims);
    const double tf = t.task.tf;
    EXPECT_GT(tf, 0.0);
    EXPECT_GE(tf, config.tf.lo - set.tf_margin);
    EXPECT_LE(tf, config.tf.hi + set.tf_margin);
    if (!set.outside) {
      EXPECT_FALSE(OnAxis(tf, config.tf.Values())) << "tf " << tf << " on the grid";
    }
    int outside = 0;
    for (size_t i = 0; i < dims; ++i) {
      for (int side = 0; side < 2; ++side) {
        const GridAxis& axis = side == 0 ? config.start[i] : config.goal[i];
        const double x = side == 0 ? t.start_coordinates(i) : t.goal_coordinates(i);
        const double lo = std::min(axis.lo, axis.hi), hi = std::max(axis.lo, axis.hi);
        EXPECT_GE(x, lo - set.margin) << "coordinate " << i;
        EXPECT_LE(x, hi + set.margin) << "coordinate " << i;
        if (x < lo || x > hi) ++outside;
        if (!set.outside) {
          EXPECT_FALSE(OnAxis(x, axis.Values()))
              << "coordinate " << i << " = " << x << " on the grid";
        }
      }
    }
    if (set.outside) {
      EXPECT_GE(outside, 1) << "no coordinate outside the training ranges";
    } else {
      EXPECT_EQ(outside, 0) << "a coordinate outside the training ranges";
    }
    for (const Requirement& r : config.requirements) {
      EXPECT_TRUE(r.Holds(t.start_coordinates, t.goal_coordinates)) << r.type;
    }
    if (!config.cartesian) {
      EXPECT_EQ(t.task.q0, t.start_coordinates);
      EXPECT_EQ(t.task.qf, t.goal_coordinates);
    } else {
      dynamics::Data data(robot.model);
      for (int side = 0; side < 2; ++side) {
        dynamics::ForwardKinematics(robot.model, data, side == 0 ? t.task.q0 : t.task.qf);
        const Eigen::Vector3d p = dynamics::ToolPose(robot.model, data).translation();
        EXPECT_LT((p - (side == 0 ? t.start_coordinates : t.goal_coordinates)).norm(), 1e-9);
      }
    }
    for (int i = 0; i < robot.model.nv(); ++i) {
      EXPECT_GE(t.task.q0(i), robot.model.limits[i].lower);
      EXPECT_LE(t.task.q0(i), robot.model.limits[i].upper);
      EXPECT_GE(t.task.qf(i), robot.model.limits[i].lower);
      EXPECT_LE(t.task.qf(i), robot.model.limits[i].upper);
    }
  }
}

TEST(Dataset, EvaluationSetsInsideAndOutsideTheTrainingRanges) {
  for (const auto& [text, robot_name] :
       {std::pair<std::string, std::string>{PendulumConfigText(), "pendulum"},
        std::pair<std::string, std::string>{Ur5eConfigText(), "ur5e"}}) {
    SCOPED_TRACE(robot_name);
    const DatasetConfig config = ParseDatasetConfig(text, robot_name + "-eval.json");
    const dynamics::Robot& robot = RobotNamed(robot_name);
    ASSERT_GT(config.inside.count, 0);
    ASSERT_GT(config.outside.count, 0);
    ASSERT_FALSE(config.inside.outside);
    ASSERT_TRUE(config.outside.outside);
    for (const EvaluationSetConfig& set : {config.inside, config.outside}) {
      const GridExpansion a = DrawEvaluationSet(config, robot, set);
      CheckEvaluationSet(config, robot, set, a);
      // Deterministic for a seed ...
      ExpectEqualSets(a, DrawEvaluationSet(config, robot, set));
      // ... and different for another.
      EvaluationSetConfig reseeded = set;
      reseeded.seed = set.seed + 1000;
      const GridExpansion b = DrawEvaluationSet(config, robot, reseeded);
      CheckEvaluationSet(config, robot, reseeded, b);
      EXPECT_FALSE(SameSets(a, b)) << "seed " << set.seed << " and " << reseeded.seed;
    }
    // The inside and outside sets differ from each other too.
    EXPECT_FALSE(SameSets(DrawEvaluationSet(config, robot, config.inside),
                          DrawEvaluationSet(config, robot, config.outside)));
  }
}

}  // namespace
}  // namespace ecotraj::ocp
