#include "ecotraj/learning/planner/candidate_trajectory.h"

#include <algorithm>
#include <cassert>
#include <string>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {

void PredictionToTrajectory(const ocp::Task& task, bool residual, const double* xi, int count,
                            Eigen::Ref<Eigen::MatrixXd> q, Eigen::Ref<Eigen::MatrixXd> v,
                            Eigen::Ref<Eigen::MatrixXd> a) noexcept {
  const double tf = task.tf;
  for (int g = 0; g < count; ++g) {
    if (residual) {
      const ocp::Derivatives2 h = ocp::CubicBlend(xi[g]);
      q.col(g) += task.q0 + h.value * (task.qf - task.q0);
      v.col(g) = (v.col(g) + h.d1 * (task.qf - task.q0)) / tf;
      a.col(g) = (a.col(g) + h.d2 * (task.qf - task.q0)) / (tf * tf);
    } else {
      v.col(g) /= tf;
      a.col(g) /= tf * tf;
    }
  }
}

namespace {

// The prediction of candidate c at t[0..count) (xi in ws->xi), with `parts`.
const Prediction& Predict(const Planner& planner, PlannerWorkspace* ws, int candidate,
                          const double* t, int count, PredictionParts parts) noexcept {
  assert(count <= planner.capacity());
  const double tf = ws->task.tf;
  double* xi = ws->xi.data();
  for (int g = 0; g < count; ++g) xi[g] = std::min(1.0, std::max(0.0, t[g] / tf));
  const CandidatePredictor& predictor = planner.predictor();
  ws->prediction->full_precision = true;  // the regressor itself (no float rounding noise)
  if (candidate != Planner::kPolished) {
    predictor.EvaluateOne(candidate, xi, count, ws->prediction.get(), 0, parts);
    ws->prediction->full_precision = false;
    return ws->prediction->candidates[candidate];
  }
  // The combination needs the best candidate, and the others only as polish directions.
  if (planner.polish_directions().span()) {
    predictor.EvaluateAll(xi, count, ws->prediction.get(), 0, parts);
  } else {
    predictor.EvaluateOne(ws->result.best, xi, count, ws->prediction.get(), 0, parts);
  }
  ws->prediction->full_precision = false;
  CombinePolished(planner, ws, xi, count, parts);
  return ws->polish.combination;
}

}  // namespace

void EvaluateCandidate(const Planner& planner, PlannerWorkspace* ws, int candidate, const double* t,
                       int count, Eigen::Ref<Eigen::MatrixXd> q, Eigen::Ref<Eigen::MatrixXd> v,
                       Eigen::Ref<Eigen::MatrixXd> a) noexcept {
  const Prediction& p =
      Predict(planner, ws, candidate, t, count, PredictionParts::kValuesAndDerivatives);
  q.leftCols(count) = p.y.leftCols(count);
  v.leftCols(count) = p.dy.leftCols(count);
  a.leftCols(count) = p.ddy.leftCols(count);
  PredictionToTrajectory(ws->task, planner.residual(), ws->xi.data(), count, q, v, a);
}

void EvaluateCandidatePositions(const Planner& planner, PlannerWorkspace* ws, int candidate,
                                const double* t, int count,
                                Eigen::Ref<Eigen::MatrixXd> q) noexcept {
  const Prediction& p = Predict(planner, ws, candidate, t, count, PredictionParts::kValues);
  q.leftCols(count) = p.y.leftCols(count);
  if (!planner.residual()) return;
  const ocp::Task& task = ws->task;
  const double* xi = ws->xi.data();
  for (int g = 0; g < count; ++g) {
    q.col(g) += task.q0 + ocp::CubicBlend(xi[g]).value * (task.qf - task.q0);
  }
}

namespace {

class CandidateTrajectoryView final : public ocp::Trajectory {
 public:
  CandidateTrajectoryView(const Planner* planner, PlannerWorkspace* ws, int candidate)
      : planner_(planner), ws_(ws), candidate_(candidate) {}
  int nv() const override { return planner_->model().nv(); }
  double tf() const override { return ws_->task.tf; }
  void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                Eigen::Ref<Eigen::VectorXd> a) const override {
    const int n = nv();
    EvaluateCandidate(
        *planner_, ws_, candidate_, &t, 1, Eigen::Map<Eigen::MatrixXd>(q.data(), n, 1),
        Eigen::Map<Eigen::MatrixXd>(v.data(), n, 1), Eigen::Map<Eigen::MatrixXd>(a.data(), n, 1));
  }
  // In batches of the workspace's capacity: the regressor evaluates them as one product.
  void EvaluateMany(const double* t, int count, Eigen::Ref<Eigen::MatrixXd> q,
                    Eigen::Ref<Eigen::MatrixXd> v, Eigen::Ref<Eigen::MatrixXd> a) const override {
    const int batch = std::max(1, planner_->capacity());
    for (int first = 0; first < count; first += batch) {
      const int m = std::min(batch, count - first);
      EvaluateCandidate(*planner_, ws_, candidate_, t + first, m, q.middleCols(first, m),
                        v.middleCols(first, m), a.middleCols(first, m));
    }
  }
  void EvaluatePositions(const double* t, int count, Eigen::Ref<Eigen::MatrixXd> q) const override {
    const int batch = std::max(1, planner_->capacity());
    for (int first = 0; first < count; first += batch) {
      const int m = std::min(batch, count - first);
      EvaluateCandidatePositions(*planner_, ws_, candidate_, t + first, m, q.middleCols(first, m));
    }
  }

 private:
  const Planner* planner_;
  PlannerWorkspace* ws_;
  int candidate_;
};

}  // namespace

std::unique_ptr<ocp::Trajectory> CandidateTrajectory(const Planner& planner, PlannerWorkspace* ws,
                                                     int candidate) {
  if (ws == nullptr || ws->owner != &planner.predictor() || !HoldsPlan(ws->result.status)) {
    throw InvalidArgument("CandidateTrajectory: the workspace holds no plan of this planner");
  }
  const bool polished =
      candidate == Planner::kPolished && ws->result.returned == Planner::kPolished;
  if (!polished && (candidate < 0 || candidate >= planner.num_candidates())) {
    throw InvalidArgument("CandidateTrajectory: candidate " + std::to_string(candidate) +
                          " is not one of the " + std::to_string(planner.num_candidates()) +
                          " candidates" +
                          (candidate == Planner::kPolished ? " (the plan was not polished)" : ""));
  }
  return std::make_unique<CandidateTrajectoryView>(&planner, ws, candidate);
}

}  // namespace ecotraj::learning
