#include "ecotraj/learning/planner/ensemble_predictor.h"

#include "ecotraj/dynamics/base/error.h"

namespace ecotraj::learning {
namespace {

struct EnsembleWorkspace final : PredictorWorkspace {
  std::vector<Eigen::VectorXd> x, base;  // per member: normalised inputs, first-layer task part
  Mlp::ForwardModeWorkspace layers;      // shared by the members (evaluated one after another)
};

}  // namespace

EnsemblePredictor::EnsemblePredictor(const NnEnsemble& ensemble, bool float32)
    : CandidatePredictor(
          ensemble.nv(),
          ensemble.members.empty() ? TargetKind::kResidual : ensemble.members.front().kind(),
          static_cast<int>(ensemble.members.size()) + 1, "member"),
      members_(ensemble.members) {
  if (members_.empty()) throw InvalidArgument("the ensemble has no members");
  for (const ResidualNetwork& m : members_) {
    if (m.mlp().sizes() != members_.front().mlp().sizes() || m.kind() != target()) {
      throw InvalidArgument("the ensemble's members differ in their layer sizes or kind");
    }
    if (float32) params_f_.push_back(m.parameters.cast<float>());
  }
}

std::unique_ptr<PredictorWorkspace> EnsemblePredictor::MakeWorkspace(int capacity) const {
  auto ws = std::make_unique<EnsembleWorkspace>();
  ws->candidates.assign(num_candidates(), Prediction(nv(), capacity));
  const Mlp& mlp = members_.front().mlp();
  ws->x.assign(members_.size(), Eigen::VectorXd::Zero(mlp.inputs()));
  ws->base.assign(members_.size(), Eigen::VectorXd::Zero(mlp.sizes()[1]));
  ws->layers = mlp.MakeForwardModeWorkspace(capacity, float32());
  return ws;
}

void EnsemblePredictor::SetTask(const ocp::Task& task, PredictorWorkspace* ws) const noexcept {
  EnsembleWorkspace& w = ws->As<EnsembleWorkspace>();
  for (size_t k = 0; k < members_.size(); ++k) {
    members_[k].TaskBase(task.q0, task.qf, task.tf, w.x[k], w.base[k]);
  }
}

void EnsemblePredictor::EvaluateMember(int k, const double* xi, int count, PredictorWorkspace* ws,
                                       int first, PredictionParts parts) const noexcept {
  EnsembleWorkspace& w = ws->As<EnsembleWorkspace>();
  Prediction& p = w.candidates[k + 1];
  members_[k].PredictAlongXi(w.base[k], xi, count, &w.layers, p.y.middleCols(first, count),
                             p.dy.middleCols(first, count), p.ddy.middleCols(first, count),
                             params_f_.empty() || w.full_precision ? nullptr : params_f_[k].data(),
                             parts == PredictionParts::kValuesAndDerivatives);
}

void EnsemblePredictor::Evaluate(int only, const double* xi, int count, PredictorWorkspace* ws,
                                 int first, PredictionParts parts) const noexcept {
  if (only > 0) {
    EvaluateMember(only - 1, xi, count, ws, first, parts);
    return;
  }
  // Every candidate: the members, then their mean.
  const int m = static_cast<int>(members_.size());
  for (int k = 0; k < m; ++k) EvaluateMember(k, xi, count, ws, first, parts);
  std::vector<Prediction>& c = ws->candidates;
  const double inv = 1.0 / static_cast<double>(m);
  const bool derivatives = parts == PredictionParts::kValuesAndDerivatives;
  c[0].y.middleCols(first, count).setZero();
  if (derivatives) {
    c[0].dy.middleCols(first, count).setZero();
    c[0].ddy.middleCols(first, count).setZero();
  }
  for (int k = 1; k <= m; ++k) {
    c[0].y.middleCols(first, count) += inv * c[k].y.middleCols(first, count);
    if (!derivatives) continue;
    c[0].dy.middleCols(first, count) += inv * c[k].dy.middleCols(first, count);
    c[0].ddy.middleCols(first, count) += inv * c[k].ddy.middleCols(first, count);
  }
}

void EnsemblePredictor::StdDev(const double* xi, int count, PredictorWorkspace* ws,
                               Eigen::Ref<Eigen::MatrixXd> std_dev) const noexcept {
  const int m = static_cast<int>(members_.size());
  const std::vector<Prediction>& c = ws->candidates;
  std_dev.leftCols(count).setZero();
  if (m < 2) return;
  for (int k = 1; k <= m; ++k) {
    std_dev.leftCols(count) +=
        (c[k].y.leftCols(count) - c[0].y.leftCols(count)).array().square().matrix();
  }
  std_dev.leftCols(count) = (std_dev.leftCols(count) / (m - 1.0)).array().sqrt().matrix();
}

}  // namespace ecotraj::learning
