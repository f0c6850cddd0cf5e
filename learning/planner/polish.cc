#include "ecotraj/learning/planner/polish.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ecotraj/dynamics/rnea_derivatives.h"
#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {
namespace {

// s(xi) P_k(2 xi - 1), k < count, with both xi-derivatives (Legendre recurrence in x = 2 xi - 1).
void PolishBasis(double xi, int count, double* d, double* dd, double* ddd) {
  const ocp::Derivatives2 s = ocp::BoundaryScaling(xi);
  const double x = 2.0 * xi - 1.0;
  double p0 = 1.0, p0x = 0.0, p0xx = 0.0, p1 = x, p1x = 1.0, p1xx = 0.0;
  for (int k = 0; k < count; ++k) {
    const double p = k == 0 ? p0 : p1, px = 2.0 * (k == 0 ? p0x : p1x),
                 pxx = 4.0 * (k == 0 ? p0xx : p1xx);
    d[k] = s.value * p;
    dd[k] = s.d1 * p + s.value * px;
    ddd[k] = s.d2 * p + 2.0 * s.d1 * px + s.value * pxx;
    if (k >= 1) {  // advance: p0 <- P_k, p1 <- P_{k+1}
      const double n = k;
      const double p2 = ((2 * n + 1) * x * p1 - n * p0) / (n + 1);
      const double p2x = p0x + (2 * n + 1) * p1;
      const double p2xx = p0xx + (2 * n + 1) * p1x;
      p0 = p1, p0x = p1x, p0xx = p1xx;
      p1 = p2, p1x = p2x, p1xx = p2xx;
    }
  }
}

// Coefficients x (joint scales - 1, other candidates' weights, basis) into ws->polish and the
// combination at the evaluation points.
void SetCombination(const Planner& planner, PlannerWorkspace* ws,
                    const Eigen::Ref<const Eigen::VectorXd>& x) noexcept {
  PolishWorkspace& p = ws->polish;
  const PolishDirections& dirs = planner.polish_directions();
  const int n = planner.model().nv(), candidates = planner.num_candidates(), b = ws->result.best;
  const int basis = dirs.basis(), first_basis = n + dirs.num_span();
  p.scale = Eigen::VectorXd::Ones(n) + x.head(n);
  for (int k = 0, col = n; k < candidates; ++k) {
    p.weight(k) = k == b || !dirs.span() ? 0.0 : x(col);
    if (k != b && dirs.span()) ++col;
  }
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < basis; ++k) p.basis(j, k) = x(first_basis + j * basis + k);
  }
  const Eigen::VectorXd& points = planner.evaluation_points();
  CombinePolished(planner, ws, points.data(), static_cast<int>(points.size()));
}

// The Gauss-Newton gradient ws->polish.gradient and matrix ws->polish.normal around `at`.
void PolishModel(const Planner& planner, PlannerWorkspace* ws, const Prediction& at) noexcept {
  PolishWorkspace& p = ws->polish;
  EnergyScoreWorkspace& s = ws->score;
  const dynamics::Model& model = planner.model();
  const EnergyScore& score = planner.score();
  const PolishDirections& dirs = planner.polish_directions();
  const int n = model.nv(), candidates = planner.num_candidates(), b = ws->result.best;
  const int basis = dirs.basis(), first_basis = n + dirs.num_span();
  const int nodes = score.num_nodes();
  const ocp::Task& task = ws->task;
  const double tf = task.tf;
  const std::vector<Prediction>& c = ws->prediction->candidates;
  p.normal.setZero();
  p.gradient.setZero();
  p.dir_q.setZero();
  p.dir_v.setZero();
  p.dir_a.setZero();
  double d[3][kMaxPolishBasis];
  for (int g = 0; g < nodes; ++g) {
    const ocp::Derivatives2 h = ocp::CubicBlend(score.nodes()(g));
    s.q = task.q0 + h.value * (task.qf - task.q0) + at.y.col(g);
    s.v = ((task.qf - task.q0) * h.d1 + at.dy.col(g)) / tf;
    s.a = ((task.qf - task.q0) * h.d2 + at.ddy.col(g)) / (tf * tf);
    dynamics::ComputeRneaDerivatives(model, s.data, s.q, s.v, s.a);
    for (int j = 0; j < n; ++j) {
      p.dir_q(j, j) = c[b].y(j, g);
      p.dir_v(j, j) = c[b].dy(j, g) / tf;
      p.dir_a(j, j) = c[b].ddy(j, g) / (tf * tf);
    }
    for (int k = 0, col = n; k < candidates && dirs.span(); ++k) {
      if (k == b) continue;
      p.dir_q.col(col) = c[k].y.col(g) - c[b].y.col(g);
      p.dir_v.col(col) = (c[k].dy.col(g) - c[b].dy.col(g)) / tf;
      p.dir_a.col(col) = (c[k].ddy.col(g) - c[b].ddy.col(g)) / (tf * tf);
      ++col;
    }
    PolishBasis(score.nodes()(g), basis, d[0], d[1], d[2]);
    for (int j = 0, col = first_basis; j < n; ++j) {
      for (int k = 0; k < basis; ++k, ++col) {
        p.dir_q(j, col) = d[0][k];
        p.dir_v(j, col) = d[1][k] / tf;
        p.dir_a(j, col) = d[2][k] / (tf * tf);
      }
    }
    p.jac.noalias() = s.data.dtau_dq * p.dir_q;
    p.jac.noalias() += s.data.dtau_dv * p.dir_v;
    p.jac.noalias() += s.data.M * p.dir_a;
    const double w = score.weights()(g) * tf;
    for (int i = 0; i < n; ++i) {
      const dynamics::Actuator& act = model.actuators[i];
      p.rjac.row(i) = (2.0 * w * act.r) * p.jac.row(i);
      p.gradient.noalias() += (s.data.tau(i) * 2.0 * w * act.r) * p.jac.row(i).transpose();
      const double vi = s.v(i), dfric = act.FrictionTorqueDerivative(vi);
      p.gradient.noalias() +=
          (w * (s.data.tau_friction(i) + vi * dfric)) * p.dir_v.row(i).transpose();
      p.normal.noalias() += (2.0 * w * dfric) * p.dir_v.row(i).transpose() * p.dir_v.row(i);
    }
    p.normal.noalias() += p.jac.transpose() * p.rjac;
  }
}

double ScoreCombinationNow(const Planner& planner, PlannerWorkspace* ws) noexcept {
  return planner.score().Score(ws->task, ws->task_potential, &ws->polish.combination, true,
                               &ws->score);
}

}  // namespace

PolishWorkspace::PolishWorkspace(const PolishDirections& directions, int nv, int candidates,
                                 int capacity)
    : combination(nv, capacity) {
  const int m = directions.size();
  for (Eigen::MatrixXd* d : {&dir_q, &dir_v, &dir_a, &jac, &rjac}) d->resize(nv, m);
  basis = Eigen::MatrixXd::Zero(nv, directions.basis());
  normal.resize(m, m);
  factor.resize(m, m);
  gradient.resize(m);
  step = Eigen::VectorXd::Zero(m);
  trial.resize(m);
  scale = Eigen::VectorXd::Ones(nv);
  weight = Eigen::VectorXd::Zero(candidates);
}

void CombinePolished(const Planner& planner, PlannerWorkspace* ws, const double* xi, int count,
                     PredictionParts parts_wanted) noexcept {
  const PolishWorkspace& p = ws->polish;
  const std::vector<Prediction>& c = ws->prediction->candidates;
  Prediction& out = ws->polish.combination;
  const int b = ws->result.best, basis = planner.polish_directions().basis();
  Eigen::MatrixXd Prediction::*parts[3] = {&Prediction::y, &Prediction::dy, &Prediction::ddy};
  const int num_parts = parts_wanted == PredictionParts::kValues ? 1 : 3;
  for (int r = 0; r < num_parts; ++r) {
    Eigen::MatrixXd Prediction::*part = parts[r];
    Eigen::MatrixXd& o = out.*part;
    o.leftCols(count) = p.scale.asDiagonal() * (c[b].*part).leftCols(count);
    for (int k = 0; k < planner.num_candidates(); ++k) {
      if (k == b || p.weight(k) == 0.0) continue;
      o.leftCols(count) +=
          p.weight(k) * ((c[k].*part).leftCols(count) - (c[b].*part).leftCols(count));
    }
  }
  if (basis == 0 || p.basis.isZero(0.0)) return;
  double d[3][kMaxPolishBasis];
  for (int g = 0; g < count; ++g) {
    PolishBasis(xi[g], basis, d[0], d[1], d[2]);
    for (int r = 0; r < num_parts; ++r) {
      for (int k = 0; k < basis; ++k) (out.*parts[r]).col(g) += d[r][k] * p.basis.col(k);
    }
  }
}

void PolishBest(const Planner& planner, PlannerWorkspace* ws) noexcept {
  PlanResult& res = ws->result;
  PolishWorkspace& p = ws->polish;
  p.step.setZero();  // x: r(x) = r_b + sum_j x_j d_j, linear in x; x = 0 is the best candidate
  for (int iteration = 0; iteration < planner.options().polish_iterations; ++iteration) {
    PolishModel(planner, ws, iteration == 0 ? ws->prediction->candidates[res.best] : p.combination);
    // A small ridge keeps the solve defined when directions coincide (equal members, say).
    p.factor = p.normal;
    p.factor.diagonal().array() += 1e-9 * std::max(p.normal.diagonal().maxCoeff(), 1e-300);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(p.factor);
    if (llt.info() != Eigen::Success) break;
    p.gradient = -p.gradient;
    llt.solveInPlace(p.gradient);  // dx
    if (!p.gradient.allFinite()) break;
    bool improved = false;
    for (int attempt = 0; attempt < 3 && !improved; ++attempt, p.gradient *= 0.5) {
      p.trial = p.step + p.gradient;
      SetCombination(planner, ws, p.trial);
      const double e = ScoreCombinationNow(planner, ws);
      if (std::isfinite(e) && e < res.energy_j) {
        res.energy_j = e;
        res.returned = Planner::kPolished;
        p.step = p.trial;
        improved = true;
      }
    }
    if (!improved) break;
  }
  if (res.returned == Planner::kPolished) SetCombination(planner, ws, p.step);  // last trial
}

Eigen::VectorXd PolishGradient(const Planner& planner, PlannerWorkspace* ws) {
  if (!HoldsPlan(ws->result.status) || !planner.residual()) return {};
  const Eigen::VectorXd& points = planner.evaluation_points();
  // The predictions may hold other points (EvaluateCandidate).
  planner.predictor().EvaluateAll(points.data(), static_cast<int>(points.size()),
                                  ws->prediction.get());
  PolishModel(planner, ws, ws->prediction->candidates[ws->result.best]);
  Eigen::VectorXd g = ws->polish.gradient;
  if (ws->result.returned == Planner::kPolished) SetCombination(planner, ws, ws->polish.step);
  return g;
}

double ScorePolishCombination(const Planner& planner, PlannerWorkspace* ws,
                              const Eigen::VectorXd& x) {
  if (!HoldsPlan(ws->result.status) || !planner.residual() ||
      x.size() != planner.polish_directions().size()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const Eigen::VectorXd& points = planner.evaluation_points();
  planner.predictor().EvaluateAll(points.data(), static_cast<int>(points.size()),
                                  ws->prediction.get());
  SetCombination(planner, ws, x);
  const double e = ScoreCombinationNow(planner, ws);
  if (ws->result.returned == Planner::kPolished) SetCombination(planner, ws, ws->polish.step);
  return e;
}

}  // namespace ecotraj::learning
