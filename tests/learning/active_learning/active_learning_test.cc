// Active learning (learning/active_learning/active_learning.h) on the SCARA (2 joints), with
// regressors trained briefly on oracle solutions of tasks inside a small box: the picked tasks are
// the k most uncertain, the update splits the new rows between train and test under new ids, the GP
// refit lowers the uncertainty where data was added and moves the planner's saving on a far task
// toward the oracle's, ensembles are fine-tuned from their weights (and, on the pendulum, their
// spread drops at the added tasks), the added rows are the oracle's trajectory (and exactly what
// the dataset generator writes), and bad input is refused by name.
// (Over 500 lines: the SCARA models are trained once for all of its cases.)
#include "ecotraj/learning/active_learning/active_learning.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/generate.h"
#include "ecotraj/ocp/dataset/grid.h"
#include "ecotraj/ocp/prior.h"
#include "tests/common/files.h"
#include "tests/common/tasks.h"

namespace ecotraj::learning {
namespace {

constexpr double kRateHz = 5.0;  // of the base data and the added rows

// The base data: oracle solutions of 16 tasks inside q0, qf in [-1, 1], tf in [1, 2], at 10 Hz
// (about 250 rows), split 80/20 by sample.
class ActiveLearningTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    robot_ = new dynamics::Robot(dynamics::LoadRobot("scara"));
    const ocp::MinEnergyOracle oracle(*robot_);
    ResidualDataset like;
    like.nv = 2;
    like.system = like.robot = "scara";
    ResidualDataset data = like;
    const std::vector<ocp::Task> tasks = Tasks(12, 1.0, 7);
    for (size_t j = 0; j < tasks.size(); ++j) {
      const ocp::OracleSolution s = oracle.Solve(tasks[j]);
      ASSERT_TRUE(s.converged());
      const ResidualDataset rows = SamplesOf(tasks[j], *s.trajectory, kRateHz, j, like);
      if (data.size() == 0) {
        data = rows;
      } else {
        data.inputs.conservativeResize(data.size() + rows.size(), Eigen::NoChange);
        data.inputs.bottomRows(rows.size()) = rows.inputs;
        data.residual.conservativeResize(data.inputs.rows(), Eigen::NoChange);
        data.residual.bottomRows(rows.size()) = rows.residual;
        data.q.conservativeResize(data.inputs.rows(), Eigen::NoChange);
        data.q.bottomRows(rows.size()) = rows.q;
        data.trajectory.insert(data.trajectory.end(), rows.trajectory.begin(),
                               rows.trajectory.end());
      }
    }
    data.hash = "base";
    const Split split = SplitBySample(data.size(), 0.2, 3);
    train_ = new ResidualDataset(data.Subset(split.train));
    test_ = new ResidualDataset(data.Subset(split.test));
    NnTrainOptions nn;
    nn.max_iterations = 150;
    nn.weight_decay = 1e-3;
    ensemble_ = new NnEnsemble;
    TrainEnsemble(ensemble_, TargetKind::kResidual, {8, 8}, 3, *train_, *test_, nn, 2);
    gp_ = new GpRegressor;
    TrainGp(gp_, TargetKind::kResidual, *train_, *test_, GpOptions());
  }
  static void TearDownTestSuite() {
    delete robot_;
    delete train_;
    delete test_;
    delete ensemble_;
    delete gp_;
  }

  // More inducing inputs than rows: every row is one (TrainGp draws them from the rows), so
  // the refit can represent every added task.
  static GpTrainOptions GpOptions() {
    GpTrainOptions o;
    o.inducing = 1000;
    o.max_iterations = 20;
    return o;
  }

  // Small and fast: the data's 10 Hz, the fixture's GP settings, two threads.
  static ActiveLearningOptions Options(int k) {
    ActiveLearningOptions o;
    o.k = k;
    o.sample_rate_hz = kRateHz;
    o.refit = GpOptions();
    o.fine_tune.weight_decay = ensemble_->training.weight_decay;
    o.planner.samples = 4;
    o.threads = 2;
    return o;
  }

  // Seeded tasks with q0, qf in [-spread, spread] and tf in [1, 2] (the data: [-1, 1], [1, 2]).
  static std::vector<ocp::Task> Tasks(int count, double spread, unsigned seed) {
    return test::RandomTasks(2, count, spread, 1.0, 2.0, seed);
  }

  template <typename Model>
  static std::vector<double> PlannerUncertainties(const Model& model,
                                                  const std::vector<ocp::Task>& pool,
                                                  const PlannerOptions& options) {
    const Planner planner(robot_->model, model, options);  // throws if it refused the model
    PlannerWorkspace ws(planner);
    std::vector<double> u;
    for (const ocp::Task& task : pool) {
      EXPECT_EQ(planner.Plan(task, &ws), PlanStatus::kOk);
      u.push_back(ws.result.uncertainty);
    }
    return u;
  }

  template <typename Model>
  // The saving of the model's best candidate (the paper's planner: the polish would hide what
  // the model learnt).
  static double PlannerSaving(const Model& model, const ocp::Task& task) {
    PlannerOptions o = Options(1).planner;
    o.polish_iterations = 0;
    const Planner planner(robot_->model, model, o);
    PlannerWorkspace ws(planner);
    EXPECT_EQ(planner.Plan(task, &ws), PlanStatus::kOk);
    return ws.result.saving;
  }

  static dynamics::Robot* robot_;
  static ResidualDataset* train_;
  static ResidualDataset* test_;
  static NnEnsemble* ensemble_;
  static GpRegressor* gp_;
};
dynamics::Robot* ActiveLearningTest::robot_ = nullptr;
ResidualDataset* ActiveLearningTest::train_ = nullptr;
ResidualDataset* ActiveLearningTest::test_ = nullptr;
NnEnsemble* ActiveLearningTest::ensemble_ = nullptr;
GpRegressor* ActiveLearningTest::gp_ = nullptr;

// The k largest planner uncertainties, most uncertain first, from planning every task here.
std::vector<int> MostUncertain(const std::vector<double>& u, int k) {
  std::vector<int> order(u.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return u[a] > u[b]; });
  return {order.begin(), order.begin() + k};
}

TEST_F(ActiveLearningTest, PicksTheKMostUncertainTasks) {
  const std::vector<ocp::Task> pool = Tasks(12, 2.0, 21);
  const ActiveLearningOptions options = Options(3);
  {
    const std::vector<double> u = PlannerUncertainties(*gp_, pool, options.planner);
    GpRegressor gp = *gp_;
    ResidualDataset train = *train_, test = *test_;
    const ActiveLearningReport r = ActiveLearn(*robot_, pool, options, &gp, &train, &test);
    EXPECT_EQ(r.uncertainty_before, u);
    EXPECT_EQ(r.picked, MostUncertain(u, 3));
  }
  {
    const std::vector<double> u = PlannerUncertainties(*ensemble_, pool, options.planner);
    NnEnsemble nn = *ensemble_;
    ResidualDataset train = *train_, test = *test_;
    const ActiveLearningReport r = ActiveLearn(*robot_, pool, options, &nn, &train, &test);
    EXPECT_EQ(r.uncertainty_before, u);
    EXPECT_EQ(r.picked, MostUncertain(u, 3));
  }
}

// The update adds the picked tasks' rows under new ids, split 80/20 between train and test,
// and records the new data hash in the model.
template <typename Model>
void CheckUpdate(const ActiveLearningReport& r, const Model& model, const ResidualDataset& train0,
                 const ResidualDataset& train, const ResidualDataset& test0,
                 const ResidualDataset& test, const std::vector<ocp::Task>& pool, int k) {
  ASSERT_EQ(static_cast<int>(r.picked.size()), k);
  ASSERT_EQ(static_cast<int>(r.solutions.size()), k);
  EXPECT_EQ(r.tasks_added, k) << r.message;
  EXPECT_TRUE(r.message.empty()) << r.message;
  int rows = 0;
  for (int p : r.picked) rows += static_cast<int>(std::ceil(pool[p].tf * kRateHz - 1e-9)) + 1;
  EXPECT_EQ(r.samples_added + r.test_samples_added, rows);
  EXPECT_EQ(r.test_samples_added, static_cast<int>(std::round(0.2 * rows)));
  EXPECT_EQ(train.size(), train0.size() + r.samples_added);
  EXPECT_EQ(test.size(), test0.size() + r.test_samples_added);
  EXPECT_NE(train.hash, train0.hash);
  EXPECT_NE(test.hash, test0.hash);
  EXPECT_EQ(model.data_hash, train.hash);
  EXPECT_EQ(train.inputs.topRows(train0.size()), train0.inputs);  // old rows kept
  EXPECT_EQ(test.inputs.topRows(test0.size()), test0.inputs);
  std::set<int> old_ids(train0.trajectory.begin(), train0.trajectory.end());
  old_ids.insert(test0.trajectory.begin(), test0.trajectory.end());
  std::set<int> new_ids;
  for (int row = train0.size(); row < train.size(); ++row) new_ids.insert(train.trajectory[row]);
  for (int row = test0.size(); row < test.size(); ++row) new_ids.insert(test.trajectory[row]);
  for (int id : new_ids) EXPECT_EQ(old_ids.count(id), 0u) << "id " << id;
  EXPECT_EQ(std::set<int>(r.trajectory_ids.begin(), r.trajectory_ids.end()), new_ids);
  EXPECT_EQ(static_cast<int>(new_ids.size()), k);
}

TEST_F(ActiveLearningTest, GpRefitLowersTheUncertaintyAtThePickedTasks) {
  const std::vector<ocp::Task> pool = Tasks(10, 2.0, 22);
  const ActiveLearningOptions options = Options(3);
  GpRegressor gp = *gp_;
  ResidualDataset train = *train_, test = *test_;
  const ActiveLearningReport r = ActiveLearn(*robot_, pool, options, &gp, &train, &test);
  CheckUpdate(r, gp, *train_, train, *test_, test, pool, 3);
  for (int p : r.picked) {
    EXPECT_LT(r.uncertainty_after[p], r.uncertainty_before[p]) << "pool task " << p;
  }
  EXPECT_EQ(r.uncertainty_after, PlannerUncertainties(gp, pool, options.planner));
  EXPECT_EQ(gp.joints.front().State().inducing.rows(), train.size());  // all rows, as before
}

// Fine-tuning starts from the members' weights and normalisers and keeps, per member, the
// iterate with the lowest loss on the enlarged test set (so never a worse one than the start).
// The uncertainty at the picked tasks is not asserted here: these tiny members fit the far
// SCARA tasks poorly and their spread there can grow (see the pendulum test below, where it drops).
TEST_F(ActiveLearningTest, EnsembleIsFineTunedFromItsWeights) {
  const std::vector<ocp::Task> pool = Tasks(10, 2.0, 23);
  const ActiveLearningOptions options = Options(3);
  NnEnsemble nn = *ensemble_;
  ResidualDataset train = *train_, test = *test_;
  const ActiveLearningReport r = ActiveLearn(*robot_, pool, options, &nn, &train, &test);
  CheckUpdate(r, nn, *train_, train, *test_, test, pool, 3);
  EXPECT_EQ(r.uncertainty_after, PlannerUncertainties(nn, pool, options.planner));
  ASSERT_EQ(r.fine_tune.size(), nn.members.size());
  for (size_t m = 0; m < nn.members.size(); ++m) {
    EXPECT_EQ(nn.members[m].input.shift, ensemble_->members[m].input.shift);
    EXPECT_EQ(nn.members[m].input.scale, ensemble_->members[m].input.scale);
    EXPECT_EQ(nn.members[m].output.scale, ensemble_->members[m].output.scale);
    const NnTrainReport& f = r.fine_tune[m];
    EXPECT_LE(f.iterations, 200);
    ASSERT_FALSE(f.test_loss.empty());
    // The run starts at the member's weights: its first test loss is theirs.
    EXPECT_NEAR(
        f.test_loss.front(),
        NetworkLoss(ensemble_->members[m], test, 0.0, ensemble_->members[m].parameters, nullptr),
        1e-9 * f.test_loss.front());
    EXPECT_LE(f.test_loss[f.best_iteration], f.test_loss.front());
  }
}

// The ensemble's uncertainty drops at the tasks it added, on the pendulum: base data from
// tasks in q0, qf in [-pi/4, pi/4] (the paper's training box), pool tasks in [-pi/2, pi/2].
TEST(ActiveLearningPendulum, EnsembleUncertaintyDropsAtThePickedTasks) {
  const dynamics::Robot robot = dynamics::LoadRobot("pendulum");
  const ocp::MinEnergyOracle oracle(robot);
  std::mt19937 rng(41);
  auto tasks = [&](int count, double spread) {
    std::uniform_real_distribution<double> u(-spread, spread), t(1.0, 1.5);
    std::vector<ocp::Task> out;
    for (int k = 0; k < count; ++k) {
      out.push_back(
          {Eigen::VectorXd::Constant(1, u(rng)), Eigen::VectorXd::Constant(1, u(rng)), t(rng)});
    }
    return out;
  };
  ResidualDataset like;
  like.nv = 1;
  like.system = like.robot = "pendulum";
  ResidualDataset data = like;
  const std::vector<ocp::Task> base = tasks(12, M_PI / 4);
  for (size_t j = 0; j < base.size(); ++j) {
    const ocp::OracleSolution s = oracle.Solve(base[j]);
    ASSERT_TRUE(s.converged());
    const ResidualDataset rows = SamplesOf(base[j], *s.trajectory, 20.0, j, like);
    const int old = data.size();
    data.inputs.conservativeResize(old + rows.size(), rows.inputs.cols());
    data.inputs.bottomRows(rows.size()) = rows.inputs;
    data.residual.conservativeResize(old + rows.size(), 1);
    data.residual.bottomRows(rows.size()) = rows.residual;
    data.q.conservativeResize(old + rows.size(), 1);
    data.q.bottomRows(rows.size()) = rows.q;
    data.trajectory.insert(data.trajectory.end(), rows.trajectory.begin(), rows.trajectory.end());
  }
  data.hash = "base";
  const Split split = SplitBySample(data.size(), 0.2, 3);
  ResidualDataset train = data.Subset(split.train), test = data.Subset(split.test);
  NnTrainOptions nn;
  nn.max_iterations = 300;
  nn.weight_decay = 1e-2;
  NnEnsemble ensemble;
  TrainEnsemble(&ensemble, TargetKind::kResidual, {16, 16}, 4, train, test, nn, 2);
  ActiveLearningOptions o;
  o.k = 3;
  o.sample_rate_hz = 20.0;
  o.fine_tune.weight_decay = nn.weight_decay;
  o.threads = 2;
  const std::vector<ocp::Task> pool = tasks(12, M_PI / 2);
  const ActiveLearningReport r = ActiveLearn(robot, pool, o, &ensemble, &train, &test);
  ASSERT_EQ(r.tasks_added, 3) << r.message;
  // Measured: 60x to 90x lower here (9x to 50x for other seeds).
  for (int p : r.picked) {
    EXPECT_LT(r.uncertainty_after[p], 0.25 * r.uncertainty_before[p]) << "pool task " << p;
  }
  EXPECT_EQ(static_cast<int>(r.fine_tune.size()), 4);
}

// Every added row is the oracle's trajectory: q = prior + residual, q(t) the solution's, the
// residual exactly 0 at xi = 0 and 1, samples at the rate with the last one at tf (no test share
// here, so all of them are in train, in order).
TEST_F(ActiveLearningTest, AddedRowsReproduceTheOraclesTrajectory) {
  const std::vector<ocp::Task> pool = Tasks(6, 2.0, 24);
  ActiveLearningOptions options = Options(2);
  options.test_fraction = 0.0;
  GpRegressor gp = *gp_;
  ResidualDataset train = *train_, test = *test_;
  const ActiveLearningReport r = ActiveLearn(*robot_, pool, options, &gp, &train, &test);
  ASSERT_EQ(r.tasks_added, 2) << r.message;
  EXPECT_EQ(r.test_samples_added, 0);
  EXPECT_EQ(test.size(), test_->size());
  int row = train_->size();
  for (int i = 0; i < 2; ++i) {
    const ocp::Task& task = pool[r.picked[i]];
    const ocp::OracleSolution& s = r.solutions[i];
    ASSERT_TRUE(s.converged());
    const int rows = static_cast<int>(std::ceil(task.tf * options.sample_rate_hz - 1e-9)) + 1;
    const ocp::CubicPrior prior(task.q0, task.qf, task.tf);
    Eigen::VectorXd q(2), v(2), a(2), p(2), pv(2), pa(2);
    for (int j = 0; j < rows; ++j, ++row) {
      ASSERT_LT(row, train.size());
      EXPECT_EQ(train.trajectory[row], r.trajectory_ids[i]);
      const double xi = train.inputs(row, 0);
      const double t = j == rows - 1 ? task.tf : j / options.sample_rate_hz;
      EXPECT_DOUBLE_EQ(xi * task.tf, t);
      EXPECT_EQ(train.inputs.row(row).segment(1, 2).transpose(), task.q0);
      EXPECT_EQ(train.inputs.row(row).segment(3, 2).transpose(), task.qf);
      EXPECT_EQ(train.inputs(row, 5), task.tf);
      s.trajectory->Evaluate(t, q, v, a);
      prior.Evaluate(t, p, pv, pa);
      EXPECT_LE((train.q.row(row).transpose() - q).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE((train.q.row(row) - train.residual.row(row) - p.transpose()).cwiseAbs().maxCoeff(),
                1e-14)
          << "q = prior + residual at row " << row;
      if (j == 0 || j == rows - 1) {
        EXPECT_EQ(xi, j == 0 ? 0.0 : 1.0);
        EXPECT_EQ(train.residual.row(row).cwiseAbs().maxCoeff(), 0.0);
      }
    }
  }
  EXPECT_EQ(row, train.size());
}

// SamplesOf gives exactly the rows ocp::GenerateDataset writes (here read back from its
// samples.csv) for the same task, rate and oracle.
TEST_F(ActiveLearningTest, SamplesOfIsWhatTheDatasetGeneratorWrites) {
  const char* config_text = R"({
    "format": "ecotraj-dataset-config",
    "version": 1,
    "system": "scara",
    "robot": "scara",
    "sample_rate_hz": 17,
    "tf_s": {"range": [1.3, 1.3], "samples": 1},
    "space": "joint",
    "start": [{"range": [0.2, 0.2], "samples": 1}, {"range": [-0.4, -0.4], "samples": 1}],
    "goal": [{"range": [0.9, 0.9], "samples": 1}, {"range": [0.7, 0.7], "samples": 1}]
  })";
  const ocp::DatasetConfig config = ocp::ParseDatasetConfig(config_text, "active-learning.json");
  const ocp::GridExpansion grid = ocp::ExpandGrid(config, *robot_);
  ASSERT_EQ(grid.tasks.size(), 1u);
  ResidualDataset written;
  {
    const test::TempDir dir("active_learning_test");
    ASSERT_TRUE(ocp::GenerateDataset(config, *robot_, grid, dir.str(), {}).complete);
    written = LoadResidualDataset(dir.str());
  }

  const ocp::Task& task = grid.tasks[0].task;
  const ocp::OracleSolution s = ocp::MinEnergyOracle(*robot_, config.oracle).Solve(task);
  ASSERT_TRUE(s.converged());
  const ResidualDataset rows = SamplesOf(task, *s.trajectory, 17.0, 0, written);
  EXPECT_EQ(rows.size(), 24);  // ceil(1.3 * 17) = 23 intervals
  EXPECT_EQ(rows.inputs, written.inputs);
  EXPECT_EQ(rows.residual, written.residual);
  EXPECT_EQ(rows.q, written.q);
  EXPECT_EQ(rows.trajectory, written.trajectory);
  EXPECT_EQ(rows.robot, written.robot);
  EXPECT_EQ(rows.nv, 2);

  // Any other trajectory: r = q - prior (here the prior itself, so r = 0 everywhere).
  const ocp::ResidualSplineTrajectory prior_only(task, 5, 4);
  struct Wrapped : ocp::Trajectory {
    explicit Wrapped(const ocp::Trajectory& t) : inner(t) {}
    int nv() const override { return inner.nv(); }
    double tf() const override { return inner.tf(); }
    void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                  Eigen::Ref<Eigen::VectorXd> a) const override {
      inner.Evaluate(t, q, v, a);
    }
    const ocp::Trajectory& inner;
  };
  const ResidualDataset zero = SamplesOf(task, Wrapped(prior_only), 17.0, 5, written);
  EXPECT_LE(zero.residual.cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(zero.trajectory, std::vector<int>(24, 5));

  EXPECT_THROW(SamplesOf(task, *s.trajectory, 0.0, 0, written), ecotraj::InvalidArgument);
  ocp::Task other = task;
  other.tf = 2.0;
  EXPECT_THROW(SamplesOf(other, *s.trajectory, 17.0, 0, written), ecotraj::InvalidArgument);
  other = task;
  other.qf(0) += 0.1;
  EXPECT_THROW(SamplesOf(other, *s.trajectory, 17.0, 0, written), ecotraj::InvalidArgument);
}

// A pool of tasks inside the data and one far outside it: the GP picks the far one, and after
// the refit the planner's saving on it is closer to the oracle's.
TEST_F(ActiveLearningTest, SavingOnAFarTaskMovesTowardTheOracles) {
  std::vector<ocp::Task> pool = Tasks(8, 1.0, 25);
  const ocp::Task far{(Eigen::VectorXd(2) << 3.0, -2.6).finished(),
                      (Eigen::VectorXd(2) << -1.5, 2.5).finished(), 1.2};
  pool.insert(pool.begin() + 3, far);
  const ActiveLearningOptions options = Options(1);
  GpRegressor gp = *gp_;
  ResidualDataset train = *train_, test = *test_;
  const double before = PlannerSaving(gp, far);
  const ActiveLearningReport r = ActiveLearn(*robot_, pool, options, &gp, &train, &test);
  ASSERT_EQ(r.picked, std::vector<int>{3});
  ASSERT_EQ(r.tasks_added, 1) << r.message;
  const double oracle = r.solutions[0].saving();
  const double after = PlannerSaving(gp, far);
  EXPECT_LT(std::abs(after - oracle), std::abs(before - oracle))
      << "saving before " << before << ", after " << after << ", oracle " << oracle;
}

// A solve that does not converge is reported and not added; the model and data stay as they were.
TEST_F(ActiveLearningTest, UnconvergedSolvesAreNotAdded) {
  const std::vector<ocp::Task> pool = Tasks(5, 2.5, 26);
  ActiveLearningOptions options = Options(2);
  options.oracle.max_iterations = 1;
  GpRegressor gp = *gp_;
  ResidualDataset train = *train_, test = *test_;
  const ActiveLearningReport r = ActiveLearn(*robot_, pool, options, &gp, &train, &test);
  ASSERT_EQ(r.solutions.size(), 2u);
  int skipped = 0;
  for (int i = 0; i < 2; ++i) {
    if (r.solutions[i].converged()) continue;
    ++skipped;
    EXPECT_EQ(r.trajectory_ids[i], -1);
    EXPECT_NE(r.message.find("pool task " + std::to_string(r.picked[i]) + " not added: oracle"),
              std::string::npos)
        << r.message;
  }
  ASSERT_EQ(skipped, 2) << "the solves converged in one iteration";
  EXPECT_EQ(r.tasks_added, 0);
  EXPECT_EQ(r.samples_added, 0);
  EXPECT_EQ(train.size(), train_->size());
  EXPECT_EQ(train.hash, train_->hash);
  EXPECT_EQ(gp.data_hash, gp_->data_hash);
  EXPECT_EQ(r.uncertainty_after, r.uncertainty_before);
}

TEST_F(ActiveLearningTest, BadInputIsRefusedWithAMessage) {
  const std::vector<ocp::Task> pool = Tasks(4, 1.0, 27);
  GpRegressor gp = *gp_;
  NnEnsemble nn = *ensemble_;
  ResidualDataset train = *train_, test = *test_;
  auto message = [&](const ActiveLearningOptions& o, const std::vector<ocp::Task>& tasks,
                     bool use_gp) -> std::string {
    try {
      if (use_gp) {
        ActiveLearn(*robot_, tasks, o, &gp, &train, &test);
      } else {
        ActiveLearn(*robot_, tasks, o, &nn, &train, &test);
      }
    } catch (const ecotraj::InvalidArgument& e) {
      return e.what();
    }
    return "(no exception)";
  };
  for (const bool use_gp : {true, false}) {
    SCOPED_TRACE(use_gp ? "GP" : "NN ensemble");
    ActiveLearningOptions o = Options(0);
    EXPECT_NE(message(o, pool, use_gp).find("k = 0 must be >= 1"), std::string::npos);
    o.k = 5;
    EXPECT_NE(message(o, pool, use_gp).find("k = 5 exceeds the pool size 4"), std::string::npos);
    o.k = 1;
    std::vector<ocp::Task> bad = pool;
    bad[2].qf(1) = 3.5;  // above joint2's upper limit 3
    const std::string m = message(o, bad, use_gp);
    EXPECT_NE(m.find("pool task 2"), std::string::npos) << m;
    EXPECT_NE(m.find("upper limit"), std::string::npos) << m;
    bad = pool;
    bad[1].q0 = Eigen::VectorXd::Zero(3);
    EXPECT_NE(message(o, bad, use_gp).find("pool task 1"), std::string::npos);
    o.sample_rate_hz = -1.0;
    EXPECT_NE(message(o, pool, use_gp).find("sample_rate_hz"), std::string::npos);
    o = Options(1);
    o.threads = 0;
    EXPECT_NE(message(o, pool, use_gp).find("threads"), std::string::npos);
  }
  ActiveLearningOptions o = Options(1);
  o.fine_tune.fine_tune = false;
  EXPECT_NE(message(o, pool, false).find("fine_tune"), std::string::npos);
  NnEnsemble other = *ensemble_;
  other.robot = "ur5e";
  EXPECT_THROW(ActiveLearn(*robot_, pool, Options(1), &other, &train, &test),
               ecotraj::InvalidArgument);
  // Nothing was changed by the refused calls.
  EXPECT_EQ(train.size(), train_->size());
  EXPECT_EQ(train.hash, train_->hash);
  EXPECT_EQ(nn.members.front().parameters, ensemble_->members.front().parameters);
}

}  // namespace
}  // namespace ecotraj::learning
