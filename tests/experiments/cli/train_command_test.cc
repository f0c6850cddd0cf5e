// `ecotraj train` on a tiny pendulum dataset: the model files load with the requested settings
// and the dataset's hash, the same file for any number of threads, the printed split and test
// RMSE recomputed from the data and the loaded model, the loss curves CSV, the naive targets and
// the split by trajectory, and the refusal of bad input with exit status 1.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/nn_trainer.h"
#include "ecotraj/learning/residual_dataset.h"
#include "tests/common/files.h"
#include "tests/common/tables.h"
#include "tests/experiments/cli/run_cli.h"

namespace ecotraj::cli {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;
using Result = testing::CliResult;

// 4 trajectories of 21 samples (2 x 2 grid, tf = 1 s, 20 Hz).
class CliTrain : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir("cli_train");
    test::WriteBytes(tmp_->path() / "tiny.json", R"({
      "format": "ecotraj-dataset-config", "version": 1, "system": "pendulum", "robot": "pendulum",
      "sample_rate_hz": 20, "tf_s": {"range": [1.0, 1.0], "samples": 1}, "space": "joint",
      "start": [{"range": ["-pi/4", "pi/4"], "samples": 2}],
      "goal": [{"range": ["-pi/8", "pi/8"], "samples": 2}]})");
    const Result r = RunCli({"dataset", "--robot", "pendulum", "--config", *tmp_ / "tiny.json",
                             "--out", *tmp_ / "data", "--sets", "grid"});
    ASSERT_EQ(r.code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete tmp_; }

  static std::string Data() { return *tmp_ / "data"; }
  static std::string Path(const std::string& name) { return *tmp_ / name; }
  // `train` for the pendulum on the dataset, writing `model_file`.
  static Result Train(const std::string& model, const std::string& model_file,
                      std::vector<std::string> extra) {
    std::vector<std::string> args = {"train",   "--robot", "pendulum", "--data",        Data(),
                                     "--model", model,     "--out",    Path(model_file)};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunCli(args);
  }
  static test::TempDir* tmp_;
};
test::TempDir* CliTrain::tmp_ = nullptr;

// The numbers of the first match of `pattern` (one group per number) in `text`.
std::vector<double> Numbers(const std::string& text, const std::string& pattern) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(pattern))) {
    ADD_FAILURE() << "no '" << pattern << "' in:\n" << text;
    return std::vector<double>(8, std::nan(""));
  }
  std::vector<double> x;
  for (std::size_t i = 1; i < m.size(); ++i) x.push_back(std::stod(m[i].str()));
  return x;
}

// RMSE of `predict` (the mean prediction of r, or of q for the naive target) over the rows.
template <typename Model>
double Rmse(const Model& model, const learning::ResidualDataset& data, bool naive) {
  const int n = data.nv;
  double sum = 0;
  Eigen::VectorXd mean, std_dev;
  for (int k = 0; k < data.size(); ++k) {
    const Eigen::VectorXd x = data.inputs.row(k).transpose();
    model.Predict(x(0), x.segment(1, n), x.segment(1 + n, n), x(2 * n + 1), &mean, &std_dev);
    const Eigen::VectorXd target = (naive ? data.q : data.residual).row(k).transpose();
    sum += (mean - target).squaredNorm();
  }
  return std::sqrt(sum / (data.size() * n));
}

// The printed split and test RMSE, against the library's split of the data and the model file.
template <typename Model>
void ExpectReportedFit(const std::string& out, const Model& model,
                       const learning::ResidualDataset& data, const learning::Split& split,
                       bool naive) {
  const std::vector<double> counts = Numbers(out, R"((\d+) train / (\d+) test samples)");
  EXPECT_EQ(counts[0], split.train.size());
  EXPECT_EQ(counts[1], split.test.size());
  EXPECT_EQ(split.train.size() + split.test.size(), static_cast<std::size_t>(data.size()));
  const double test_rmse = Numbers(out, R"(test ([0-9.e+-]+) rad)")[0];
  // Printed with 4 significant digits.
  EXPECT_NEAR(test_rmse, Rmse(model, data.Subset(split.test), naive), 1e-3 * test_rmse) << out;
}

TEST_F(CliTrain, EnsembleFileHoldsWhatWasAskedAndTheCurves) {
  const Result t = Train("nn", "nn.json",
                         {"--members", "2", "--hidden", "8,8", "--max-iterations", "30",
                          "--threads", "1", "--curves", Path("curves.csv")});
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("2 members, hidden 8 8"), std::string::npos) << t.out;
  ASSERT_TRUE(fs::exists(Path("nn.json")));
  const learning::ResidualDataset data = learning::LoadResidualDataset(Data());
  ASSERT_EQ(data.size(), 84);
  const learning::NnEnsemble e = learning::LoadEnsemble(Path("nn.json"));
  EXPECT_EQ(e.robot, "pendulum");
  EXPECT_EQ(e.data_hash, data.hash);
  EXPECT_EQ(e.nv(), 1);
  ASSERT_EQ(e.members.size(), 2u);
  for (const learning::ResidualNetwork& m : e.members) {
    EXPECT_EQ(m.kind(), learning::TargetKind::kResidual);
  }
  EXPECT_EQ(e.training.max_iterations, 30);
  ExpectReportedFit(t.out, e, data, learning::SplitBySample(data.size(), 0.2, 1), false);
  // The target's spread over the whole dataset: the RMS of r about its column means.
  const double spread =
      std::sqrt((data.residual.rowwise() - data.residual.colwise().mean()).squaredNorm() /
                data.residual.size());
  const double printed = Numbers(t.out, R"(target's spread ([0-9.e+-]+) rad)")[0];
  EXPECT_NEAR(printed, spread, 1e-3 * spread);

  // The result does not depend on the threads.
  ASSERT_EQ(Train("nn", "nn2.json",
                  {"--members", "2", "--hidden", "8,8", "--max-iterations", "30", "--threads", "2"})
                .code,
            0);
  EXPECT_EQ(test::ReadBytes(Path("nn.json")), test::ReadBytes(Path("nn2.json")));

  // Loss curves: both members from iteration 0, one row per iteration up to the budget.
  const test::TextTable curves = test::ReadCsvFile(Path("curves.csv"));
  EXPECT_EQ(curves.header,
            (std::vector<std::string>{"member", "iteration", "train_loss", "test_loss"}));
  EXPECT_GE(curves.num_rows(), 2u * 2u);  // both members, at least the initial point and one more
  std::map<int, int> next;                // member -> the next iteration expected
  for (std::size_t r = 0; r < curves.num_rows(); ++r) {
    const int member = static_cast<int>(curves.Number(r, "member"));
    EXPECT_TRUE(member == 0 || member == 1) << member;
    EXPECT_EQ(curves.Number(r, "iteration"), next[member]) << "row " << r + 1;
    ++next[member];
    const double train = curves.Number(r, "train_loss"), test = curves.Number(r, "test_loss");
    EXPECT_TRUE(std::isfinite(train) && train >= 0) << "row " << r + 1;
    EXPECT_TRUE(std::isfinite(test) && test >= 0) << "row " << r + 1;
  }
  ASSERT_EQ(next.size(), 2u);
  for (const auto& [member, rows] : next) {
    EXPECT_GE(rows, 2) << member;
    EXPECT_LE(rows, 31) << member;  // the initial point and at most 30 iterations
  }
}

TEST_F(CliTrain, GpFileHoldsWhatWasAsked) {
  const Result g = Train("gp", "gp.json", {"--inducing", "20", "--max-iterations", "10"});
  ASSERT_EQ(g.code, 0) << g.err;
  EXPECT_NE(g.out.find("one sparse GP per joint, 20 inducing points"), std::string::npos) << g.out;
  const learning::ResidualDataset data = learning::LoadResidualDataset(Data());
  const learning::GpRegressor gp = learning::LoadGp(Path("gp.json"));
  EXPECT_EQ(gp.robot, "pendulum");
  EXPECT_EQ(gp.data_hash, data.hash);
  EXPECT_EQ(gp.kind, learning::TargetKind::kResidual);
  EXPECT_EQ(gp.nv(), 1);
  ExpectReportedFit(g.out, gp, data, learning::SplitBySample(data.size(), 0.2, 1), false);
  const std::vector<double> iterations = Numbers(g.out, R"(joint 1: (\d+) L-BFGS iterations)");
  EXPECT_LE(iterations[0], 10);
}

TEST_F(CliTrain, NaiveTargetsAndTheSplitByTrajectory) {
  const learning::ResidualDataset data = learning::LoadResidualDataset(Data());
  const learning::Split split = learning::SplitByTrajectory(data.trajectory, 0.2, 5);
  const Result n = Train("naive-nn", "naive-nn.json",
                         {"--members", "2", "--hidden", "8,8", "--max-iterations", "20", "--split",
                          "trajectory", "--seed", "5"});
  ASSERT_EQ(n.code, 0) << n.err;
  EXPECT_NE(n.out.find("(trajectory split)"), std::string::npos) << n.out;
  const learning::NnEnsemble e = learning::LoadEnsemble(Path("naive-nn.json"));
  for (const learning::ResidualNetwork& m : e.members) {
    EXPECT_EQ(m.kind(), learning::TargetKind::kNaive);
  }
  ExpectReportedFit(n.out, e, data, split, true);
  // Whole trajectories of 21 samples are held out.
  EXPECT_EQ(split.test.size() % 21, 0u);
  EXPECT_GT(split.test.size(), 0u);

  const Result g =
      Train("naive-gp", "naive-gp.json",
            {"--inducing", "20", "--max-iterations", "5", "--split", "trajectory", "--seed", "5"});
  ASSERT_EQ(g.code, 0) << g.err;
  const learning::GpRegressor gp = learning::LoadGp(Path("naive-gp.json"));
  EXPECT_EQ(gp.kind, learning::TargetKind::kNaive);
  ExpectReportedFit(g.out, gp, data, split, true);
}

// Fine-tuning a trained ensemble with the energy term: the file keeps the members' sizes and
// normalisers, records the term, and each member's printed share is the trainer's own
// evaluation of the loaded member (NetworkEnergyShare), larger than before the fine-tuning.
TEST_F(CliTrain, EnergyFineTuningRecordsTheTermAndRaisesTheShare) {
  ASSERT_EQ(Train("nn", "base.json",
                  {"--members", "2", "--hidden", "6,6", "--max-iterations", "40", "--threads", "1"})
                .code,
            0);
  const Result t = Train("nn", "energy.json",
                         {"--init", Path("base.json"), "--energy-weight", "1", "--energy-intervals",
                          "2", "--max-iterations", "15", "--threads", "1"});
  ASSERT_EQ(t.code, 0) << t.err;
  const learning::NnEnsemble base = learning::LoadEnsemble(Path("base.json"));
  const learning::NnEnsemble e = learning::LoadEnsemble(Path("energy.json"));
  ASSERT_EQ(e.members.size(), 2u);
  EXPECT_EQ(e.training.energy_weight, 1.0);
  EXPECT_EQ(e.training.energy_intervals, 2);
  EXPECT_EQ(base.training.energy_weight, 0.0);
  EXPECT_EQ(e.members[0].mlp().sizes(), base.members[0].mlp().sizes());
  EXPECT_EQ(e.members[0].input.shift, base.members[0].input.shift);
  EXPECT_EQ(e.members[0].output.scale, base.members[0].output.scale);
  const learning::ResidualDataset data = learning::LoadResidualDataset(Data());
  const learning::Split split = learning::SplitBySample(data.size(), 0.2, 1);
  const learning::ResidualDataset train = data.Subset(split.train);
  const dynamics::Robot robot = dynamics::LoadRobot("pendulum");
  learning::NnTrainOptions o;
  o.energy_model = &robot.model;
  o.energy_intervals = 2;
  const std::vector<double> printed =
      Numbers(t.out, R"(OCP's saving, ([0-9.e+-]+) \(test [0-9.e+-]+\) ([0-9.e+-]+) )");
  ASSERT_EQ(printed.size(), 2u) << t.out;
  for (int m = 0; m < 2; ++m) {
    const double share = learning::NetworkEnergyShare(e.members[m], train, o);
    EXPECT_NEAR(printed[m], share, 1e-3 * std::max(1.0, std::abs(share))) << "member " << m;
    EXPECT_GT(share, learning::NetworkEnergyShare(base.members[m], train, o)) << "member " << m;
  }
}

TEST_F(CliTrain, RefusesBadInput) {
  auto refused = [](const Result& r, const std::string& message) {
    EXPECT_TRUE(testing::Refused(r, 1, message));
  };
  refused(RunCli({"train", "--robot", "pendulum", "--data", Path("nothing"), "--model", "nn",
                  "--out", Path("m.json")}),
          "cannot open");
  refused(Train("forest", "m.json", {}), "--model 'forest'");
  refused(RunCli({"train", "--robot", "scara", "--data", Data(), "--model", "nn", "--out",
                  Path("m.json")}),
          "is for the pendulum, not the scara");
  refused(Train("nn", "m.json", {"--hidden", "8,0"}),
          "--hidden sizes must be integers in [1, 4096]");
  refused(Train("nn", "m.json", {"--hidden", "8.5"}),
          "--hidden sizes must be integers in [1, 4096]");
  refused(Train("nn", "m.json", {"--hidden", "1e9"}),
          "--hidden sizes must be integers in [1, 4096]");
  refused(Train("nn", "m.json", {"--hidden", ""}), "--hidden is empty");
  refused(Train("nn", "m.json", {"--members", "0"}), "--members = 0 must be in [1, 256]");
  refused(Train("nn", "m.json", {"--members", "-1"}), "--members = -1 must be in [1, 256]");
  refused(Train("nn", "m.json", {"--weight-decay", "nan"}), "--weight-decay must be finite");
  refused(Train("nn", "m.json", {"--weight-decay", "-1"}), "--weight-decay must be finite");
  refused(Train("nn", "m.json", {"--patience=-5"}), "--patience must be >= 0");
  refused(Train("nn", "m.json", {"--test-interval=-3"}), "--test-interval must be >= 1");
  refused(Train("nn", "m.json", {"--max-samples-per-trajectory=-2"}),
          "--max-samples-per-trajectory must be >= 0");
  refused(Train("gp", "m.json", {"--inducing", "0"}), "--inducing must be in [1, 5000]");
  // An unwritable output is found before training: the message names it and no model is made.
  test::WriteBytes(Path("a_file"), "x");
  const Result unwritable = Train("nn", "a_file/m.json", {});
  refused(unwritable, "cannot write '" + Path("a_file/m.json"));
  EXPECT_EQ(unwritable.out.find("training time"), std::string::npos) << unwritable.out;
  refused(Train("nn", "m.json", {"--threads", "0"}), "--threads must be >= 1");
  refused(Train("nn", "m.json", {"--max-iterations", "0"}), "--max-iterations must be >= 1");
  refused(Train("nn", "m.json", {"--test-interval", "0"}), "--test-interval must be >= 1");
  refused(Train("nn", "m.json", {"--split", "random"}), "--split 'random'");
  refused(Train("gp", "m.json", {"--gp-rows", "-1"}), "--gp-rows must be >= 0");
  refused(Train("nn", "m.json", {"--energy-weight", "-1"}), "--energy-weight must be finite");
  refused(Train("nn", "m.json", {"--energy-intervals", "0"}), "--energy-intervals must be >= 1");
  refused(Train("nn", "m.json", {"--energy-tasks=-1"}), "--energy-tasks must be >= 0");
  refused(Train("nn", "m.json", {"--energy-unlabelled=-1"}), "--energy-unlabelled must be >= 0");
  refused(Train("naive-nn", "m.json", {"--energy-weight", "1"}), "for the residual model");
  refused(Train("gp", "m.json", {"--energy-weight", "1"}), "are for NN models");
  refused(Train("nn", "m.json", {"--init", Path("nothing.json")}), "nothing.json");
  EXPECT_FALSE(fs::exists(Path("m.json")));
}

}  // namespace
}  // namespace ecotraj::cli
