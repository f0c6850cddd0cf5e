// The partial store (ocp/dataset/partial_store.h): records and rows written and read back,
// manifests of another dataset refused, and, through GenerateDataset, a run killed mid-way and
// corrupted partial files, which are reported and recomputed.
#include "ecotraj/ocp/dataset/partial_store.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "ecotraj/ocp/dataset/generate.h"
#include "ecotraj/ocp/dataset/samples_file.h"
#include "tests/ocp/dataset/dataset_test_util.h"

namespace ecotraj::ocp {
namespace {

using namespace dataset_test;

TrajectoryRecord Record(int index, bool ok) {
  TrajectoryRecord r;
  r.traj = index;
  r.task = Task{Eigen::VectorXd::Constant(2, 0.25), Eigen::VectorXd::Constant(2, -0.5), 1.5};
  r.solved = true;
  r.status = "converged";
  r.iterations = 7;
  r.energy_j = 1.25;
  r.prior_energy_j = std::numeric_limits<double>::quiet_NaN();
  r.verification.integrated = true;
  r.verification.terminal_position_error = 1e-9;
  r.samples = ok ? 2 : 0;
  if (!ok) r.failure = "oracle failed: test";
  return r;
}

std::string Rows(int index) {
  SampleRows rows;
  rows.Resize(2, 2);
  for (int k = 0; k < 2; ++k) {
    rows.traj[k] = index;
    rows.xi(k) = k;
    rows.t(k) = 1.5 * k;
    rows.tf(k) = 1.5;
  }
  for (Eigen::MatrixXd* m : {&rows.q0, &rows.qf, &rows.q, &rows.prior, &rows.residual}) {
    m->setConstant(0.125);
  }
  return FormatSampleRows(rows);
}

TEST(PartialStore, WritesAndReadsRecordsAndRows) {
  TempDir dir("store");
  const PartialStore store(dir.str());
  EXPECT_EQ(store.directory(), dir / ".partial");
  EXPECT_FALSE(store.HasManifest());
  DatasetIdentity identity;
  identity.config_hash = "0123456789abcdef";
  identity.tasks = 3;
  store.Open(identity);
  EXPECT_TRUE(store.HasManifest());
  store.Open(identity);  // the same dataset again

  store.Write(Record(0, true), Rows(0));
  store.Write(Record(2, false), "");
  EXPECT_EQ(store.TrajectoryFiles(),
            (std::vector<std::string>{"traj_000000.csv", "traj_000000.json", "traj_000002.json"}));
  TrajectoryRecord r;
  std::string rows, warning;
  ASSERT_TRUE(store.Read(0, 2, &r, &rows, &warning)) << warning;
  EXPECT_TRUE(warning.empty());
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.traj, 0);
  EXPECT_EQ(r.task.q0, Record(0, true).task.q0);
  EXPECT_EQ(r.task.tf, 1.5);
  EXPECT_EQ(r.iterations, 7);
  EXPECT_TRUE(std::isnan(r.prior_energy_j)) << "NaN is stored as null and read back as NaN";
  EXPECT_EQ(r.samples, 2);
  EXPECT_EQ(rows, Rows(0));
  ASSERT_TRUE(store.Read(2, 2, &r, &rows, &warning)) << warning;
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.failure, "oracle failed: test");
  EXPECT_TRUE(rows.empty());
  EXPECT_FALSE(store.Read(1, 2, &r, &rows, &warning)) << "absent";
  EXPECT_TRUE(warning.empty());
  // Rows of another joint count, and an empty line: corrupted.
  EXPECT_FALSE(store.Read(0, 1, &r, &rows, &warning));
  EXPECT_NE(warning.find("corrupted"), std::string::npos) << warning;
  const std::string good = Rows(0);
  WriteBytes(PartialPath(dir.str(), 0, "csv"), good.substr(0, good.find('\n') + 1) + "\n");
  warning.clear();
  EXPECT_FALSE(store.Read(0, 2, &r, &rows, &warning));
  EXPECT_NE(warning.find("trajectory 0 "), std::string::npos) << warning;

  // Another dataset's manifest is refused and left as it was.
  const std::string manifest = store.ManifestText();
  DatasetIdentity other = identity;
  other.tasks = 4;
  ExpectDatasetError([&] { store.Open(other); }, {dir.str(), "partial run of another dataset"});
  EXPECT_EQ(store.ManifestText(), manifest);
  store.Remove();
  EXPECT_FALSE(fs::exists(dir / ".partial"));
  ExpectDatasetError([&] { store.ManifestText(); }, {dir.str(), "no manifest"});
}

// ---- through GenerateDataset --------------------------------------------------------------

TEST(PartialStore, ResumesAfterAKillMidRun) {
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

TEST(PartialStore, CorruptedPartialFilesAreReportedAndRecomputed) {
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

}  // namespace
}  // namespace ecotraj::ocp
