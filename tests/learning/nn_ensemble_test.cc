// NN ensembles: parallel training is deterministic, mean/std are those of the members, and model
// files round-trip exactly and refuse truncation or edits.
#include "ecotraj/learning/nn_ensemble.h"

#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <string>

#include "ecotraj/learning/model_file.h"
#include "tests/common/files.h"
#include "tests/learning/synthetic_residuals.h"

namespace ecotraj::learning {
namespace {

ResidualDataset Synthetic(int tasks, unsigned seed) {
  return testing::SyntheticResiduals(tasks, seed);
}

NnEnsemble TrainSmall(int threads, EnsembleTrainReport* report = nullptr) {
  const ResidualDataset data = Synthetic(12, 5);
  const Split split = SplitByTrajectory(data.trajectory, 0.25, 3);
  NnTrainOptions options;
  options.weight_decay = 1e-4;
  options.max_iterations = 150;
  options.seed = 11;
  NnEnsemble e;
  const EnsembleTrainReport r =
      TrainEnsemble(&e, TargetKind::kResidual, {8, 8}, 3, data.Subset(split.train),
                    data.Subset(split.test), options, threads);
  if (report) *report = r;
  return e;
}

TEST(NnEnsemble, ParallelTrainingIsDeterministicAndMembersDiffer) {
  const NnEnsemble a = TrainSmall(1), b = TrainSmall(2);
  ASSERT_EQ(a.members.size(), 3u);
  for (size_t k = 0; k < a.members.size(); ++k) {
    EXPECT_EQ(a.members[k].parameters, b.members[k].parameters) << "member " << k;
  }
  EXPECT_GT((a.members[0].parameters - a.members[1].parameters).norm(), 1e-3);
}

TEST(NnEnsemble, MeanAndStdAreThoseOfTheMembers) {
  const NnEnsemble e = TrainSmall(2);
  Eigen::VectorXd q0(2), qf(2), mean, std_dev, y(2), dy(2), ddy(2);
  q0 << 0.1, -0.3;
  qf << 0.5, 0.2;
  e.Predict(0.4, q0, qf, 1.3, &mean, &std_dev);
  Eigen::MatrixXd all(2, 3);
  for (int k = 0; k < 3; ++k) {
    e.members[k].Predict(0.4, q0, qf, 1.3, y, dy, ddy);
    all.col(k) = y;
  }
  const Eigen::VectorXd m = all.rowwise().mean();
  EXPECT_LE((mean - m).cwiseAbs().maxCoeff(), 1e-15);
  for (int i = 0; i < 2; ++i) {
    const double var = (all.row(i).array() - m(i)).square().sum() / 2.0;
    EXPECT_NEAR(std_dev(i), std::sqrt(var), 1e-15);
  }
  // The uncertainty vanishes with the residual at the boundaries.
  e.Predict(0.0, q0, qf, 1.3, &mean, &std_dev);
  EXPECT_EQ(std_dev.cwiseAbs().maxCoeff(), 0.0);
}

TEST(NnEnsemble, SaveLoadGivesIdenticalPredictions) {
  const NnEnsemble e = TrainSmall(2);
  const test::TempDir dir("nn_ensemble_test");
  const std::string path = dir / "model.json";
  SaveEnsemble(e, path);
  const NnEnsemble loaded = LoadEnsemble(path);
  ASSERT_EQ(loaded.members.size(), e.members.size());
  EXPECT_EQ(loaded.training.energy_weight, e.training.energy_weight);
  EXPECT_EQ(loaded.training.energy_intervals, e.training.energy_intervals);
  const ResidualDataset probe = Synthetic(3, 99);
  for (size_t k = 0; k < e.members.size(); ++k) {
    EXPECT_EQ(loaded.members[k].parameters, e.members[k].parameters);
    EXPECT_EQ(loaded.members[k].PredictBatch(probe.inputs),
              e.members[k].PredictBatch(probe.inputs));
  }
}

void ExpectRefused(const test::TempDir& dir, const std::string& text, const std::string& needle) {
  const std::string path = dir / "bad.json";
  test::WriteBytes(path, text);
  try {
    LoadEnsemble(path);
    FAIL() << "accepted; expected an error mentioning '" << needle << "'";
  } catch (const ModelFileError& err) {
    EXPECT_NE(std::string(err.what()).find(needle), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find(path), std::string::npos) << err.what();
  }
}

TEST(NnEnsemble, TruncatedOrEditedFilesAreRefused) {
  const NnEnsemble e = TrainSmall(2);
  const test::TempDir dir("nn_ensemble_test");
  SaveEnsemble(e, dir / "good.json");
  const std::string good = test::ReadBytes(dir / "good.json");
  ExpectRefused(dir, good.substr(0, good.size() / 2), "not valid JSON");
  // A number beyond a double's range is a parse error too (nlohmann throws it as out_of_range).
  ExpectRefused(dir, R"({"format": "ecotraj-model", "version": 1e999})", "not valid JSON");
  // Edit one parameter digit: the checksum no longer matches.
  std::string edited = good;
  const size_t members = edited.find("\"members\"");
  ASSERT_NE(members, std::string::npos);
  const size_t digit = edited.find_first_of("123456789", members);
  edited[digit] = edited[digit] == '9' ? '8' : edited[digit] + 1;
  ExpectRefused(dir, edited, "checksum");
  std::string format = good;
  format.replace(format.find("ecotraj-model"), 13, "something-els");
  ExpectRefused(dir, format, "format");
  EXPECT_THROW(LoadEnsemble(dir / "does_not_exist.json"), ModelFileError);
}

// Payloads edited and written with a valid checksum: a count that is not an integer in range, or
// a network larger than the members' parameter lists, is refused before anything of that size is
// built (each was once an out-of-range conversion, an int overflow or a giant allocation).
TEST(NnEnsemble, PayloadsOfTheWrongTypeOrSizeAreRefused) {
  const NnEnsemble e = TrainSmall(2);
  const test::TempDir dir("nn_ensemble_payload_test");
  SaveEnsemble(e, dir / "good.json");
  const model_file::Json good = model_file::Read(dir / "good.json", "nn-ensemble");
  const auto refused = [&](const std::function<void(model_file::Json&)>& edit,
                           const std::string& needle) {
    SCOPED_TRACE(needle);
    model_file::Json m = good;
    edit(m);
    model_file::Write(dir / "bad.json", m, -1);
    try {
      LoadEnsemble(dir / "bad.json");
      ADD_FAILURE() << "accepted";
    } catch (const ModelFileError& err) {
      EXPECT_NE(std::string(err.what()).find(needle), std::string::npos) << err.what();
    }
  };
  refused([](model_file::Json& m) { m["nv"] = 1e300; }, "must be an integer in [1, 64]");
  refused([](model_file::Json& m) { m["nv"] = 1 << 30; }, "must be an integer in [1, 64]");
  refused([](model_file::Json& m) { m["nv"] = 0; }, "must be an integer in [1, 64]");
  refused([](model_file::Json& m) { m["hidden"] = {8, 1e10}; }, "must be an integer in [1, 4096]");
  refused(
      [](model_file::Json& m) {
        m["hidden"] = {100000, 100000};
      },
      "must be an integer in [1, 4096]");
  refused(
      [](model_file::Json& m) {
        m["hidden"] = {4096, 4096, 4096};
      },
      "member 0 parameters must have");
  refused([](model_file::Json& m) { m["training"]["seed"] = -1; },
          "seed = -1 must be an integer in [0, 4294967295]");
  refused([](model_file::Json& m) { m["training"]["patience"] = "5"; },
          "patience = \"5\" must be an integer in [0, 2147483647]");
  refused([](model_file::Json& m) { m["training"]["energy_weight"] = -1.0; },
          "training.energy_weight must be a finite number >= 0");
  refused([](model_file::Json& m) { m["training"]["energy_weight"] = "1"; },
          "training.energy_weight must be a finite number >= 0");
  refused([](model_file::Json& m) { m["training"]["energy_intervals"] = 0; },
          "training.energy_intervals = 0 must be an integer in [1, 2147483647]");
  // Files written before the energy term: trained on the data alone.
  {
    model_file::Json old = good;
    old["training"].erase("energy_weight");
    old["training"].erase("energy_intervals");
    old["training"].erase("energy_tasks");
    old["training"].erase("energy_unlabelled_tasks");
    model_file::Write(dir / "old.json", old, -1);
    const NnEnsemble loaded = LoadEnsemble(dir / "old.json");
    EXPECT_EQ(loaded.training.energy_weight, 0.0);
    EXPECT_EQ(loaded.training.energy_intervals, NnTrainOptions{}.energy_intervals);
    EXPECT_EQ(loaded.training.energy_tasks, 0);
    EXPECT_EQ(loaded.training.energy_unlabelled_tasks, 0);
  }
  refused([](model_file::Json& m) { m["training"]["energy_tasks"] = -2; },
          "training.energy_tasks = -2 must be an integer in [0, 2147483647]");
  // The untouched payload loads.
  model_file::Write(dir / "same.json", good, -1);
  EXPECT_EQ(LoadEnsemble(dir / "same.json").members.size(), e.members.size());
}

}  // namespace
}  // namespace ecotraj::learning
