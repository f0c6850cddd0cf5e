// The planner tests' fixture: the SCARA (2 joints) with regressors trained briefly on the
// synthetic residuals, relabelled as SCARA data (q0, qf in [-1, 1] are inside its limits), seeded
// tasks, and a planner with its workspace.
#pragma once

#include <gtest/gtest.h>

#include <utility>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/learning/planner/planner.h"
#include "tests/common/tasks.h"
#include "tests/learning/synthetic_residuals.h"

namespace ecotraj::learning::testing {

/// A planner and one workspace for it.
struct TestPlanner {
  explicit TestPlanner(Planner p) : planner(std::move(p)), ws(planner) {}
  PlanStatus Plan(const ocp::Task& task) { return planner.Plan(task, &ws); }
  const PlanResult& result() const { return ws.result; }
  std::unique_ptr<ocp::Trajectory> Candidate(int c) { return CandidateTrajectory(planner, &ws, c); }
  void Evaluate(int c, const double* t, int count, Eigen::Ref<Eigen::MatrixXd> q,
                Eigen::Ref<Eigen::MatrixXd> v, Eigen::Ref<Eigen::MatrixXd> a) {
    EvaluateCandidate(planner, &ws, c, t, count, q, v, a);
  }
  Planner planner;
  PlannerWorkspace ws;
};

class PlannerFixture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    robot_ = new dynamics::Robot(dynamics::LoadRobot("scara"));
    ResidualDataset data = SyntheticResiduals(40, 7);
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

  // Seeded tasks, tf in [0.5, 3] s; `spread` widens the range beyond the training box [-1, 1]
  // (SCARA joint 2 is limited to [-3, 3]).
  static std::vector<ocp::Task> Tasks(int count, double spread, unsigned seed) {
    return test::RandomTasks(2, count, spread, 0.5, 3.0, seed);
  }

  inline static dynamics::Robot* robot_ = nullptr;
  inline static NnEnsemble* ensemble_ = nullptr;
  inline static NnEnsemble* naive_ = nullptr;
  inline static GpRegressor* gp_ = nullptr;
};

}  // namespace ecotraj::learning::testing
