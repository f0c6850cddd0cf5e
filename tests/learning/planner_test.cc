#include "ecotraj/learning/planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/prior.h"
#include "ecotraj/ocp/residual_spline.h"
#include "tests/learning/synthetic_residuals.h"

namespace ecotraj::learning {
namespace {

// The SCARA (2 joints) with regressors trained briefly on the synthetic residuals, relabelled
// as SCARA data (q0, qf in [-1, 1] are inside its limits).
class PlannerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    robot_ = new dynamics::Robot(dynamics::LoadRobot("scara"));
    ResidualDataset data = testing::SyntheticResiduals(40, 7);
    data.robot = "scara";
    const Split split = SplitBySample(data.size(), 0.2, 3);
    const ResidualDataset train = data.Subset(split.train), test = data.Subset(split.test);
    NnTrainOptions nn;
    nn.max_iterations = 150;
    nn.weight_decay = 1e-2;  // smooth in xi between the 21 samples per task
    ensemble_ = new NnEnsemble;
    TrainEnsemble(ensemble_, TargetKind::kResidual, {8, 8}, 3, train, test, nn, 2);
    naive_ = new NnEnsemble;
    TrainEnsemble(naive_, TargetKind::kNaive, {8, 8}, 2, train, test, nn, 2);
    GpTrainOptions gpo;
    gpo.inducing = 40;
    gpo.max_iterations = 20;
    gp_ = new GpRegressor;
    TrainGp(gp_, TargetKind::kResidual, train, test, gpo);
  }
  static void TearDownTestSuite() {
    delete robot_;
    delete ensemble_;
    delete naive_;
    delete gp_;
  }

  // Seeded tasks; `spread` widens the range beyond the training box [-1, 1] (SCARA joint 2 is
  // limited to [-3, 3]).
  static std::vector<ocp::Task> Tasks(int count, double spread, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-spread, spread), t(0.5, 3.0);
    std::vector<ocp::Task> tasks;
    for (int k = 0; k < count; ++k) {
      ocp::Task task{Eigen::VectorXd(2), Eigen::VectorXd(2), t(rng)};
      for (int i = 0; i < 2; ++i) task.q0(i) = u(rng), task.qf(i) = u(rng);
      tasks.push_back(task);
    }
    return tasks;
  }

  static dynamics::Robot* robot_;
  static NnEnsemble* ensemble_;
  static NnEnsemble* naive_;
  static GpRegressor* gp_;
};
dynamics::Robot* PlannerTest::robot_ = nullptr;
NnEnsemble* PlannerTest::ensemble_ = nullptr;
NnEnsemble* PlannerTest::naive_ = nullptr;
GpRegressor* PlannerTest::gp_ = nullptr;

// Largest boundary violation of every candidate of the last plan.
double WorstCandidateBoundaryError(const Planner& planner) {
  const ocp::Task& task = planner.task();
  double worst = 0.0;
  Eigen::MatrixXd q(2, 2), v(2, 2), a(2, 2);
  const double ends[2] = {0.0, task.tf};
  for (int c = Planner::kPolished; c < planner.num_candidates(); ++c) {
    if (c == -1) continue;  // not a candidate index
    planner.EvaluateCandidate(c, ends, 2, q, v, a);
    worst = std::max({worst, (q.col(0) - task.q0).cwiseAbs().maxCoeff(),
                      (q.col(1) - task.qf).cwiseAbs().maxCoeff(), v.cwiseAbs().maxCoeff()});
  }
  return worst;
}

TEST_F(PlannerTest, BoundaryConditionsHoldForEveryCandidateInsideAndFarOutside) {
  Planner nn(robot_->model, *ensemble_);
  PlannerOptions o;
  o.samples = 5;
  Planner gp(robot_->model, *gp_, o);
  ASSERT_EQ(nn.status(), PlanStatus::kOk) << nn.message();
  ASSERT_EQ(gp.status(), PlanStatus::kOk) << gp.message();
  for (double spread : {1.0, 3.0}) {
    for (const ocp::Task& task : Tasks(300, spread, 11)) {
      for (Planner* p : {&nn, &gp}) {
        ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
        EXPECT_LE(p->result().boundary_error, 1e-12);
        EXPECT_LE(WorstCandidateBoundaryError(*p), 1e-12);
      }
    }
  }
}

TEST_F(PlannerTest, NaiveModelViolatesTheBoundaryConditions) {
  Planner naive(robot_->model, *naive_);
  ASSERT_EQ(naive.status(), PlanStatus::kOk);
  EXPECT_FALSE(naive.residual());
  int violated = 0;
  const std::vector<ocp::Task> tasks = Tasks(50, 1.0, 12);
  for (const ocp::Task& task : tasks) {
    ASSERT_EQ(naive.Plan(task), PlanStatus::kOk);
    if (naive.result().boundary_error > 1e-6) ++violated;
  }
  EXPECT_EQ(violated, static_cast<int>(tasks.size()));
}

TEST_F(PlannerTest, BestIsTheLowestScoreAndNoWorseThanTheMean) {
  PlannerOptions o;
  o.samples = 8;
  Planner gp(robot_->model, *gp_, o);
  Planner nn(robot_->model, *ensemble_);
  for (const ocp::Task& task : Tasks(50, 1.0, 13)) {
    for (Planner* p : {&nn, &gp}) {
      ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
      const PlanResult& r = p->result();
      EXPECT_EQ(r.energies.size(), p->num_candidates());
      EXPECT_LE(r.candidate_energy_j, r.mean_energy_j);
      EXPECT_DOUBLE_EQ(r.candidate_energy_j, r.energies.minCoeff());
      EXPECT_DOUBLE_EQ(r.candidate_energy_j, r.energies(r.best));
      // The polish never returns more than the best candidate.
      EXPECT_LE(r.energy_j, r.candidate_energy_j);
      EXPECT_TRUE(r.returned == r.best || r.returned == Planner::kPolished);
      if (r.returned == r.best) {
        EXPECT_EQ(r.energy_j, r.candidate_energy_j);
      }
      EXPECT_DOUBLE_EQ(r.saving, (r.prior_energy_j - r.energy_j) / std::abs(r.prior_energy_j));
    }
  }
}

// The score (the energy identity under the oracle's quadrature rule) converges to the adaptive
// evaluator's energy (ocp/energy.h) as the resolution grows, for residual and naive models.
TEST_F(PlannerTest, ScoresConvergeToTheAdaptiveEnergy) {
  for (int intervals : {4, 64}) {
    PlannerOptions o;
    o.score_intervals = intervals;
    Planner nn(robot_->model, *ensemble_, o);
    Planner gp(robot_->model, *gp_, o);
    Planner naive(robot_->model, *naive_, o);
    for (const ocp::Task& task : Tasks(10, 1.0, 14)) {
      for (Planner* p : {&nn, &gp, &naive}) {
        ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
        const ocp::EnergyReport prior =
            ocp::EvaluateEnergy(robot_->model, ocp::ResidualSplineTrajectory(task, 5, 1));
        EXPECT_NEAR(p->result().prior_energy_j, prior.energy_j, 1e-8 * std::abs(prior.energy_j));
        for (int c = 0; c < p->num_candidates(); ++c) {
          const std::unique_ptr<ocp::Trajectory> traj = p->CandidateTrajectory(c);
          const ocp::EnergyReport e = ocp::EvaluateEnergy(robot_->model, *traj);
          ASSERT_TRUE(e.converged);
          const double err = std::abs(p->result().energies(c) - e.energy_j);
          EXPECT_LE(err, (intervals == 64 ? 1e-5 : 1e-1) * std::abs(e.energy_j));
        }
      }
    }
  }
}

// The same on the UR5e, where gravity does work (the SCARA's is horizontal): the potential
// energy difference stands in for int v^T g dt, for residual models (ends at q0, qf) and naive
// ones (ends anywhere). Seeded random weights; the naive members predict about q = 0.
TEST(PlannerGravityTest, ScoresIncludeThePotentialEnergyExactly) {
  const dynamics::Robot ur5e = dynamics::LoadRobot("ur5e");
  const int n = ur5e.model.nv();
  for (TargetKind kind : {TargetKind::kResidual, TargetKind::kNaive}) {
    NnEnsemble e;
    e.robot = "ur5e";
    for (int m = 0; m < 2; ++m) {
      ResidualNetwork net(kind, n, {8, 8});
      net.parameters = net.mlp().InitialParameters(m + 1);
      e.members.push_back(net);
    }
    PlannerOptions o;
    o.score_intervals = 64;
    Planner p(ur5e.model, e, o);
    ASSERT_EQ(p.status(), PlanStatus::kOk) << p.message();
    std::mt19937 rng(31);
    std::uniform_real_distribution<double> u(-2.0, 2.0), t(1.0, 3.0);
    for (int k = 0; k < 10; ++k) {
      ocp::Task task{Eigen::VectorXd(n), Eigen::VectorXd(n), t(rng)};
      for (int i = 0; i < n; ++i) task.q0(i) = u(rng), task.qf(i) = u(rng);
      ASSERT_EQ(p.Plan(task), PlanStatus::kOk);
      const ocp::EnergyReport prior =
          ocp::EvaluateEnergy(ur5e.model, ocp::ResidualSplineTrajectory(task, 5, 1));
      EXPECT_NEAR(p.result().prior_energy_j, prior.energy_j, 1e-8 * std::abs(prior.energy_j));
      if (kind == TargetKind::kResidual) {
        ASSERT_EQ(p.result().returned, Planner::kPolished) << "task " << k;
        const ocp::EnergyReport ep =
            ocp::EvaluateEnergy(ur5e.model, *p.CandidateTrajectory(Planner::kPolished));
        EXPECT_NEAR(p.result().energy_j, ep.energy_j, 1e-6 * std::abs(ep.energy_j));
      }
      for (int c = 0; c < p.num_candidates(); ++c) {
        const ocp::EnergyReport ec = ocp::EvaluateEnergy(ur5e.model, *p.CandidateTrajectory(c));
        ASSERT_TRUE(ec.converged);
        EXPECT_NEAR(p.result().energies(c), ec.energy_j, 1e-6 * std::abs(ec.energy_j))
            << TargetKindName(kind) << " task " << k << " candidate " << c;
      }
    }
  }
}

// The polish's gradient (the analytic derivative of the energy score over its directions)
// against central differences of the score, on the UR5e (gravity, Coulomb and viscous friction)
// with seeded random ensembles, and on the SCARA fixture's GP (samples as directions).
TEST(PlannerPolishTest, GradientMatchesCentralDifferences) {
  const dynamics::Robot ur5e = dynamics::LoadRobot("ur5e");
  const int n = ur5e.model.nv();
  NnEnsemble e;
  e.robot = "ur5e";
  for (int m = 0; m < 3; ++m) {
    ResidualNetwork net(TargetKind::kResidual, n, {8, 8});
    net.parameters = net.mlp().InitialParameters(m + 1);
    e.members.push_back(net);
  }
  for (bool span : {false, true}) {
    PlannerOptions o;
    o.polish_candidates = span;
    Planner p(ur5e.model, e, o);
    ASSERT_EQ(p.status(), PlanStatus::kOk);
    EXPECT_EQ(p.num_polish_directions(), n + (span ? 3 : 0) + 2 * n);
    std::mt19937 rng(37);
    std::uniform_real_distribution<double> u(-2.0, 2.0), t(1.0, 3.0);
    for (int k = 0; k < 20; ++k) {
      ocp::Task task{Eigen::VectorXd(n), Eigen::VectorXd(n), t(rng)};
      for (int i = 0; i < n; ++i) task.q0(i) = u(rng), task.qf(i) = u(rng);
      ASSERT_EQ(p.Plan(task), PlanStatus::kOk);
      const Eigen::VectorXd g = p.PolishGradient();
      ASSERT_EQ(g.size(), p.num_polish_directions());
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(g.size());
      EXPECT_DOUBLE_EQ(p.ScoreCombination(zero), p.result().candidate_energy_j);
      for (int j = 0; j < g.size(); ++j) {
        const double h = 1e-5;
        Eigen::VectorXd xp = zero, xm = zero;
        xp(j) = h;
        xm(j) = -h;
        const double numeric = (p.ScoreCombination(xp) - p.ScoreCombination(xm)) / (2 * h);
        EXPECT_NEAR(g(j), numeric, 1e-5 * (1.0 + std::abs(numeric) + g.lpNorm<Eigen::Infinity>()))
            << "task " << k << " direction " << j;
      }
    }
    EXPECT_TRUE(std::isnan(p.ScoreCombination(Eigen::VectorXd::Zero(3))));
  }
}

TEST_F(PlannerTest, PolishNeverScoresAboveTheBestCandidateAndCanBeTurnedOff) {
  PlannerOptions o;
  o.samples = 5;
  o.polish_candidates = true;  // every direction
  PlannerOptions off = o;
  off.polish_iterations = 0;
  Planner nn(robot_->model, *ensemble_, o), gp(robot_->model, *gp_, o);
  Planner nn_off(robot_->model, *ensemble_, off), gp_off(robot_->model, *gp_, off);
  int polished = 0, plans = 0;
  for (double spread : {1.0, 3.0}) {
    for (const ocp::Task& task : Tasks(40, spread, 29)) {
      for (auto [p, q] : {std::pair{&nn, &nn_off}, std::pair{&gp, &gp_off}}) {
        ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
        ASSERT_EQ(q->Plan(task), PlanStatus::kOk);
        const PlanResult& r = p->result();
        // Without the polish the result is the best candidate, as in the paper.
        EXPECT_EQ(q->result().returned, q->result().best);
        EXPECT_EQ(q->result().energy_j, r.candidate_energy_j);
        EXPECT_LE(r.energy_j, r.candidate_energy_j);
        EXPECT_LE(r.boundary_error, 1e-12);
        ++plans;
        if (r.returned == Planner::kPolished) ++polished;
      }
    }
  }
  // It helps on most tasks (a step that does not lower the score is not taken).
  EXPECT_GT(polished, plans / 2);
}

// Velocity and acceleration are the time derivatives of position (central differences).
TEST_F(PlannerTest, DerivativesMatchFiniteDifferences) {
  PlannerOptions o;
  o.samples = 3;
  Planner gp(robot_->model, *gp_, o);
  Planner nn(robot_->model, *ensemble_);
  Planner naive(robot_->model, *naive_);
  const double h = 1e-5;
  for (const ocp::Task& task : Tasks(10, 2.0, 15)) {
    for (Planner* p : {&nn, &gp, &naive}) {
      ASSERT_EQ(p->Plan(task), PlanStatus::kOk);
      for (int c = 0; c < p->num_candidates(); ++c) {
        for (double xi : {0.13, 0.5, 0.91}) {
          const double t[3] = {xi * task.tf - h, xi * task.tf, xi * task.tf + h};
          Eigen::MatrixXd q(2, 3), v(2, 3), a(2, 3);
          p->EvaluateCandidate(c, t, 3, q, v, a);
          const Eigen::VectorXd fv = (q.col(2) - q.col(0)) / (2 * h);
          const Eigen::VectorXd fa = (v.col(2) - v.col(0)) / (2 * h);
          EXPECT_LE((fv - v.col(1)).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + v.col(1).norm()));
          EXPECT_LE((fa - a.col(1)).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + a.col(1).norm()));
        }
      }
    }
  }
}

TEST_F(PlannerTest, EnsembleCandidatesAreTheMembersAndTheirMean) {
  Planner nn(robot_->model, *ensemble_);
  for (const ocp::Task& task : Tasks(5, 1.5, 16)) {
    ASSERT_EQ(nn.Plan(task), PlanStatus::kOk);
    const PlanResult& r = nn.result();
    for (int g = 0; g < r.node_t.size(); g += 7) {
      const double xi = r.node_t(g) / task.tf;
      Eigen::VectorXd mean, std_dev;
      ensemble_->Predict(xi, task.q0, task.qf, task.tf, &mean, &std_dev);
      EXPECT_LE((r.node_std.col(g) - std_dev).cwiseAbs().maxCoeff(), 1e-12);
      const ocp::CubicPrior prior(task.q0, task.qf, task.tf);
      Eigen::VectorXd p(2), pv(2), pa(2);
      prior.Evaluate(r.node_t(g), p, pv, pa);
      for (int c = 0; c < nn.num_candidates(); ++c) {
        Eigen::VectorXd want = mean;
        if (c > 0) {
          Eigen::VectorXd dy(2), ddy(2);
          ensemble_->members[c - 1].Predict(xi, task.q0, task.qf, task.tf, want, dy, ddy);
        }
        Eigen::MatrixXd q(2, 1), v(2, 1), a(2, 1);
        nn.EvaluateCandidate(c, &r.node_t(g), 1, q, v, a);
        EXPECT_LE((q.col(0) - p - want).cwiseAbs().maxCoeff(), 1e-12);
      }
    }
    EXPECT_GT(r.uncertainty, 0.0);
  }
}

TEST_F(PlannerTest, GpMeanAndStdAreThePosteriors) {
  Planner gp(robot_->model, *gp_);
  for (const ocp::Task& task : Tasks(5, 1.5, 17)) {
    ASSERT_EQ(gp.Plan(task), PlanStatus::kOk);
    const PlanResult& r = gp.result();
    for (int g = 0; g < r.node_t.size(); g += 5) {
      const double xi = r.node_t(g) / task.tf;
      Eigen::VectorXd mean, std_dev;
      gp_->Predict(xi, task.q0, task.qf, task.tf, &mean, &std_dev);
      // Variances (the square root amplifies rounding where the variance is near 0).
      for (int j = 0; j < 2; ++j) {
        const double sc = gp_->output.scale(j);
        const double sf2 = std::exp(gp_->joints[j].hyperparameters().log_signal_variance);
        EXPECT_NEAR(r.node_std(j, g) * r.node_std(j, g), std_dev(j) * std_dev(j),
                    1e-9 * sc * sc * sf2);  // cond(Kmm) ~ 1e8 times rounding
      }
      const ocp::CubicPrior prior(task.q0, task.qf, task.tf);
      Eigen::VectorXd p(2), pv(2), pa(2);
      prior.Evaluate(r.node_t(g), p, pv, pa);
      Eigen::MatrixXd q(2, 1), v(2, 1), a(2, 1);
      gp.EvaluateCandidate(0, &r.node_t(g), 1, q, v, a);
      EXPECT_LE((q.col(0) - p - mean).cwiseAbs().maxCoeff(), 1e-10);
    }
  }
}

// Empirical mean and variance of GP sample candidates at one point (joint j), minus the prior.
struct SampleMoments {
  Eigen::Vector2d mean, var;
};
SampleMoments Moments(const Planner& gp, const ocp::Task& task, double t, int samples) {
  Eigen::MatrixXd q(2, 1), v(2, 1), a(2, 1), all(2, samples);
  for (int c = 1; c <= samples; ++c) {
    gp.EvaluateCandidate(c, &t, 1, q, v, a);
    all.col(c - 1) = q.col(0);
  }
  const ocp::CubicPrior prior(task.q0, task.qf, task.tf);
  Eigen::VectorXd p(2), pv(2), pa(2);
  prior.Evaluate(t, p, pv, pa);
  SampleMoments m;
  for (int j = 0; j < 2; ++j) {
    const double mean = all.row(j).mean();
    m.mean(j) = mean - p(j);
    m.var(j) = (all.row(j).array() - mean).square().sum() / (samples - 1);
  }
  return m;
}

// Without prior features the sample functions are draws of the inducing outputs from q(u): their
// mean over many draws is the posterior mean and their variance the inducing part
// k_xm Sigma^-1 k_mx of the posterior variance, computed here from the fitted state directly.
TEST_F(PlannerTest, GpInducingSamplesHaveThePosteriorInducingSpread) {
  PlannerOptions o;
  o.samples = 4000;
  o.prior_features = 0;
  Planner gp(robot_->model, *gp_, o);
  const ocp::Task task = Tasks(1, 1.0, 18).front();
  ASSERT_EQ(gp.Plan(task), PlanStatus::kOk);
  const SampleMoments m = Moments(gp, task, 0.4 * task.tf, o.samples);
  Eigen::RowVectorXd x(6);
  x << 0.4, task.q0.transpose(), task.qf.transpose(), task.tf;
  Eigen::VectorXd pm, ps;
  gp_->Predict(0.4, task.q0, task.qf, task.tf, &pm, &ps);
  for (int j = 0; j < 2; ++j) {
    const SvgpState s = gp_->joints[j].State();
    const BoundaryKernel kernel(gp_->input, s.hyperparameters);
    const Eigen::MatrixXd kxm = kernel.Matrix(x, s.inducing);
    const Eigen::LLT<Eigen::MatrixXd> l(s.kmm);
    const Eigen::MatrixXd y = l.matrixL().solve(kxm.transpose());
    const double var_u = gp_->output.scale(j) * gp_->output.scale(j) *
                         y.col(0).dot(Eigen::LLT<Eigen::MatrixXd>(s.b).solve(y.col(0)));
    EXPECT_NEAR(m.mean(j), pm(j), 5.0 * std::sqrt(var_u / o.samples) + 1e-12);
    EXPECT_NEAR(m.var(j), var_u, 0.1 * var_u + 1e-15);
    EXPECT_LE(var_u, ps(j) * ps(j) * (1.0 + 1e-9));
  }
}

// With prior features (pathwise conditioning) the spread approaches the full posterior variance:
// far from the data (where it is the prior's) to 15 %, near it to the features' resolution; the
// mean stays the posterior's.
TEST_F(PlannerTest, GpPathwiseSamplesHaveThePosteriorSpread) {
  PlannerOptions o;
  o.samples = 1000;
  o.prior_features = 300;
  Planner gp(robot_->model, *gp_, o);
  for (double spread : {1.0, 3.0}) {
    const ocp::Task task = Tasks(1, spread, 21).front();
    ASSERT_EQ(gp.Plan(task), PlanStatus::kOk);
    const SampleMoments m = Moments(gp, task, 0.4 * task.tf, o.samples);
    Eigen::VectorXd pm, ps;
    gp_->Predict(0.4, task.q0, task.qf, task.tf, &pm, &ps);
    for (int j = 0; j < 2; ++j) {
      // The features approximate the kernel to about 1/sqrt(F) of the prior variance, which
      // bounds how well the conditional part k_xx - Q_xx is resolved where it is small.
      const double sx = ocp::BoundaryScaling(0.4).value * gp_->output.scale(j);
      const double prior_var =
          sx * sx * std::exp(gp_->joints[j].hyperparameters().log_signal_variance);
      EXPECT_NEAR(m.var(j), ps(j) * ps(j), 0.15 * ps(j) * ps(j) + 0.05 * prior_var) << spread;
      EXPECT_NEAR(m.mean(j), pm(j), 5.0 * ps(j) / std::sqrt(o.samples)) << spread;
    }
  }
}

// Joints with different numbers of inducing inputs (a warm-start refit may append some per
// joint, gp_regressor.h): the standard deviation is still the posterior's for every joint.
TEST_F(PlannerTest, GpJointsMayHaveDifferentInducingInputs) {
  GpRegressor gp = *gp_;
  ResidualDataset data = testing::SyntheticResiduals(20, 9);
  for (int j = 0; j < 2; ++j) {
    const int m = j == 0 ? 12 : 30;  // inducing inputs of joint j: the first m rows
    const Eigen::MatrixXd z = data.inputs.topRows(m);
    Eigen::VectorXd y = data.residual.col(j);
    y = (y.array() - gp.output.shift(j)) / gp.output.scale(j);
    gp.joints[j].Fit(gp.input, data.inputs, y, z, gp_->joints[j].hyperparameters());
  }
  ASSERT_NE(gp.joints[0].inducing().rows(), gp.joints[1].inducing().rows());
  Planner p(robot_->model, gp);
  ASSERT_EQ(p.status(), PlanStatus::kOk) << p.message();
  for (const ocp::Task& task : Tasks(5, 1.0, 46)) {
    ASSERT_EQ(p.Plan(task), PlanStatus::kOk);
    const PlanResult& r = p.result();
    for (int g = 0; g < r.node_t.size(); g += 3) {
      Eigen::VectorXd mean, std_dev;
      gp.Predict(r.node_t(g) / task.tf, task.q0, task.qf, task.tf, &mean, &std_dev);
      for (int j = 0; j < 2; ++j) {
        const double sc = gp.output.scale(j);
        const double sf2 = std::exp(gp.joints[j].hyperparameters().log_signal_variance);
        EXPECT_NEAR(r.node_std(j, g) * r.node_std(j, g), std_dev(j) * std_dev(j),
                    1e-9 * sc * sc * sf2);
      }
    }
  }
}

TEST_F(PlannerTest, OutputAtAnyRateEndsExactlyAtTheGoal) {
  for (bool exact : {false, true}) {
    PlannerOptions o;
    o.output_rate_hz = 37.0;
    o.max_duration_s = 5.0;
    o.exact_output = exact;
    Planner nn(robot_->model, *ensemble_, o);
    for (const ocp::Task& task : Tasks(10, 1.0, 19)) {
      ASSERT_EQ(nn.Plan(task), PlanStatus::kOk);
      const PlanResult& r = nn.result();
      EXPECT_EQ(r.points, static_cast<int>(std::ceil(task.tf * 37.0 - 1e-9)) + 1);
      EXPECT_DOUBLE_EQ(r.t(r.points - 1), task.tf);
      EXPECT_LE((r.q.col(0) - task.q0).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE((r.q.col(r.points - 1) - task.qf).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE(r.v.col(0).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE(r.v.col(r.points - 1).cwiseAbs().maxCoeff(), 1e-12);
      if (exact) {
        Eigen::MatrixXd q(2, 1), v(2, 1), a(2, 1);
        nn.EvaluateCandidate(r.returned, &r.t(3), 1, q, v, a);
        EXPECT_LE((q.col(0) - r.q.col(3)).cwiseAbs().maxCoeff(), 1e-12);
      }
    }
    const ocp::Task too_long{Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2), 6.0};
    EXPECT_EQ(nn.Plan(too_long), PlanStatus::kInvalidTask);
    EXPECT_NE(nn.DescribeInvalidTask(too_long).find("capacity"), std::string::npos);
  }
}

// Largest difference of the interpolated output (the default) from the regressor evaluated at
// every output point, relative to the residual's own largest value, velocity and acceleration,
// over seeded tasks inside and far outside the data.
Eigen::Vector3d RelativeOutputError(Planner& p, const std::vector<ocp::Task>& tasks) {
  Eigen::Vector3d worst = Eigen::Vector3d::Zero();
  for (const ocp::Task& task : tasks) {
    EXPECT_EQ(p.Plan(task), PlanStatus::kOk);
    const PlanResult& r = p.result();
    Eigen::MatrixXd q(2, r.points), v(2, r.points), a(2, r.points);
    p.EvaluateCandidate(r.returned, r.t.data(), r.points, q, v, a);
    const ocp::CubicPrior prior(task.q0, task.qf, task.tf);
    Eigen::MatrixXd rq(2, r.points), rv(2, r.points), ra(2, r.points);
    for (int k = 0; k < r.points; ++k) {
      Eigen::VectorXd pq(2), pv(2), pa(2);
      prior.Evaluate(r.t(k), pq, pv, pa);
      rq.col(k) = q.col(k) - pq;
      rv.col(k) = v.col(k) - pv;
      ra.col(k) = a.col(k) - pa;
    }
    worst = worst.cwiseMax(Eigen::Vector3d(
        (r.q.leftCols(r.points) - q).cwiseAbs().maxCoeff() / rq.cwiseAbs().maxCoeff(),
        (r.v.leftCols(r.points) - v).cwiseAbs().maxCoeff() / rv.cwiseAbs().maxCoeff(),
        (r.a.leftCols(r.points) - a).cwiseAbs().maxCoeff() / ra.cwiseAbs().maxCoeff()));
  }
  return worst;
}

// For a smooth residual the interpolated output is the regressor's to a small fraction of the
// residual, and the error falls at the Hermite orders as the knots get denser with the score
// intervals (h^6, h^5, h^4 for h / 4: factors of at least 4^5.5, 4^4.5, 4^3.5). Smooth models:
// the GP, and an ensemble of seeded initial networks. (The fixture's ensemble, trained briefly
// on 21 samples per task, wiggles between them faster than any knot spacing here resolves.)
TEST_F(PlannerTest, InterpolatedOutputMatchesTheRegressor) {
  std::vector<ocp::Task> tasks = Tasks(40, 1.0, 23);
  for (const ocp::Task& t : Tasks(40, 3.0, 24)) tasks.push_back(t);
  NnEnsemble smooth;
  smooth.robot = "scara";
  for (int m = 0; m < 3; ++m) {
    ResidualNetwork net(TargetKind::kResidual, 2, {16, 16});
    net.parameters = net.mlp().InitialParameters(m + 1);
    smooth.members.push_back(net);
  }
  PlannerOptions o;
  o.output_rate_hz = 200.0;
  o.max_duration_s = 5.0;
  o.samples = 6;
  o.polish_iterations = 0;  // the regressor's own candidates (the polish changes with the rule)
  Planner gp(robot_->model, *gp_, o);
  Planner coarse(robot_->model, smooth, o);
  o.score_intervals = 16;
  Planner fine(robot_->model, smooth, o);
  const Eigen::Vector3d gp_error = RelativeOutputError(gp, tasks);
  const Eigen::Vector3d e4 = RelativeOutputError(coarse, tasks);
  const Eigen::Vector3d e16 = RelativeOutputError(fine, tasks);
  std::printf(
      "relative output error: GP %.2e %.2e %.2e, NN 4 intervals %.2e %.2e %.2e, "
      "16 intervals %.2e %.2e %.2e\n",
      gp_error(0), gp_error(1), gp_error(2), e4(0), e4(1), e4(2), e16(0), e16(1), e16(2));
  for (const Eigen::Vector3d& e : {gp_error, e4}) {
    EXPECT_LE(e(0), 1e-6);
    EXPECT_LE(e(1), 1e-5);
    EXPECT_LE(e(2), 1e-4);
  }
  EXPECT_GE(e4(0) / e16(0), std::pow(4.0, 5.5));
  EXPECT_GE(e4(1) / e16(1), std::pow(4.0, 4.5));
  EXPECT_GE(e4(2) / e16(2), std::pow(4.0, 3.5));
}

TEST_F(PlannerTest, BadInputGetsAStatus) {
  Planner nn(robot_->model, *ensemble_);
  const ocp::Task good{Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2), 1.0};
  ASSERT_EQ(nn.Plan(good), PlanStatus::kOk);
  std::vector<ocp::Task> bad(5, good);
  bad[0].q0(1) = std::nan("");
  bad[1].tf = 0.0;
  bad[2].tf = -1.0;
  bad[3].qf = Eigen::VectorXd::Ones(3);
  bad[4].qf(1) = 3.5;  // above joint2's upper limit 3
  for (const ocp::Task& task : bad) {
    EXPECT_EQ(nn.Plan(task), PlanStatus::kInvalidTask);
    EXPECT_EQ(nn.result().status, PlanStatus::kInvalidTask);
    EXPECT_FALSE(nn.DescribeInvalidTask(task).empty());
  }
  EXPECT_NE(nn.DescribeInvalidTask(bad[4]).find("upper limit"), std::string::npos);
  bad[0].tf = std::nan("");
  bad[0].q0(1) = 0.0;
  EXPECT_EQ(nn.Plan(bad[0]), PlanStatus::kInvalidTask);

  NnEnsemble other = *ensemble_;
  other.robot = "ur5e";
  Planner wrong(robot_->model, other);
  EXPECT_EQ(wrong.status(), PlanStatus::kModelMismatch);
  EXPECT_NE(wrong.message().find("ur5e"), std::string::npos);
  EXPECT_EQ(wrong.Plan(good), PlanStatus::kModelMismatch);
  const dynamics::Robot pendulum = dynamics::LoadRobot("pendulum");
  EXPECT_EQ(Planner(pendulum.model, *gp_).status(), PlanStatus::kModelMismatch);
  PlannerOptions o;
  o.score_intervals = 0;
  EXPECT_EQ(Planner(robot_->model, *ensemble_, o).status(), PlanStatus::kModelMismatch);
}

TEST_F(PlannerTest, DeterministicWithASeed) {
  PlannerOptions o;
  o.samples = 6;
  o.seed = 5;
  Planner a(robot_->model, *gp_, o), b(robot_->model, *gp_, o);
  o.seed = 6;
  Planner c(robot_->model, *gp_, o);
  const ocp::Task task = Tasks(1, 1.0, 20).front();
  ASSERT_EQ(a.Plan(task), PlanStatus::kOk);
  ASSERT_EQ(b.Plan(task), PlanStatus::kOk);
  ASSERT_EQ(c.Plan(task), PlanStatus::kOk);
  EXPECT_EQ(a.result().energies, b.result().energies);
  EXPECT_NE(a.result().energies.tail(6), c.result().energies.tail(6));
  EXPECT_EQ(a.result().energies(0), c.result().energies(0));  // the mean does not depend on it
}

TEST_F(PlannerTest, RefineLowersTheEnergyTowardTheOracle) {
  Planner nn(robot_->model, *ensemble_);
  const ocp::Task task{(Eigen::VectorXd(2) << -0.5, 0.3).finished(),
                       (Eigen::VectorXd(2) << 0.8, -0.6).finished(), 1.2};
  ASSERT_EQ(nn.Plan(task), PlanStatus::kOk);
  const double candidate =
      ocp::EvaluateEnergy(robot_->model, *nn.CandidateTrajectory(nn.result().best)).energy_j;
  RefineOptions ro;
  ro.oracle.max_iterations = 50;
  ro.oracle.verify = false;
  const ocp::OracleSolution refined = nn.Refine(*robot_, ro);
  ocp::OracleOptions oo;
  oo.verify = false;
  const ocp::OracleSolution optimum = ocp::MinEnergyOracle(*robot_, oo).Solve(task);
  ASSERT_TRUE(optimum.converged());
  EXPECT_LE(refined.energy.energy_j, candidate);
  EXPECT_NEAR(refined.energy.energy_j, optimum.energy.energy_j,
              1e-6 * std::abs(optimum.energy.energy_j));
}

}  // namespace
}  // namespace ecotraj::learning
