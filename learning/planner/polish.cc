#include "ecotraj/learning/planner/polish.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ecotraj/dynamics/rnea_derivatives.h"
#include "ecotraj/learning/matmul.h"
#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {
namespace {

Eigen::MatrixXd Prediction::*const kParts[3] = {&Prediction::y, &Prediction::dy, &Prediction::ddy};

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
// combination at the first `count` evaluation points.
void SetCombination(const Planner& planner, PlannerWorkspace* ws,
                    const Eigen::Ref<const Eigen::VectorXd>& x, int count) noexcept {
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
  CombinePolishedAtEvaluationPoints(planner, ws, count);
}

int AllPoints(const Planner& planner) {
  return static_cast<int>(planner.evaluation_points().size());
}

// The directions' q, v and a at column `col` of the predictions (an evaluation point) into
// dir_q, dir_v and dir_a: a direction other than the span's moves one joint j (its scale, or a
// basis function), so only its row j is set.
void NodeDirections(const Planner& planner, PlannerWorkspace* ws, int col) noexcept {
  PolishWorkspace& p = ws->polish;
  const PolishDirections& dirs = planner.polish_directions();
  const int n = planner.model().nv(), candidates = planner.num_candidates(), b = ws->result.best;
  const int basis = dirs.basis(), span = dirs.num_span(), first_basis = n + span;
  const double tf = ws->task.tf;
  const std::vector<Prediction>& c = ws->prediction->candidates;
  for (int j = 0; j < n; ++j) {
    p.dir_q(j, j) = c[b].y(j, col);
    p.dir_v(j, j) = c[b].dy(j, col) / tf;
    p.dir_a(j, j) = c[b].ddy(j, col) / (tf * tf);
  }
  for (int k = 0, e = n; k < candidates && span > 0; ++k) {
    if (k == b) continue;
    p.dir_q.col(e) = c[k].y.col(col) - c[b].y.col(col);
    p.dir_v.col(e) = (c[k].dy.col(col) - c[b].dy.col(col)) / tf;
    p.dir_a.col(e) = (c[k].ddy.col(col) - c[b].ddy.col(col)) / (tf * tf);
    ++e;
  }
  const double* d0 = dirs.table(0).col(col).data();
  const double* d1 = dirs.table(1).col(col).data();
  const double* d2 = dirs.table(2).col(col).data();
  for (int j = 0, e = first_basis; j < n; ++j) {
    for (int k = 0; k < basis; ++k, ++e) {
      p.dir_q(j, e) = d0[k];
      p.dir_v(j, e) = d1[k] / tf;
      p.dir_a(j, e) = d2[k] / (tf * tf);
    }
  }
}

// The friction term's gradient at joint i of a node, w (tau_f(v) + v tau_f'(v)) dv/dx, added to
// ws->polish.gradient over the directions that move joint i; returns tau_f'(v).
double AddFrictionGradient(const dynamics::Actuator& act, int i, double v, double w,
                           PolishWorkspace* p) noexcept {
  const double dfric = act.FrictionTorqueDerivative(v);
  const double gv = w * (act.FrictionTorque(v) + v * dfric);
  const int* moving = p->moving.row(i).data();
  for (int x = 0; x < static_cast<int>(p->moving.cols()); ++x) {
    p->gradient(moving[x]) += gv * p->dir_v(i, moving[x]);
  }
  return dfric;
}

// The Gauss-Newton gradient ws->polish.gradient and matrix ws->polish.normal (its lower
// triangle) around `at`. A direction other than the span's moves one joint j, so its column of J
// is tau's derivative columns for j times the direction's q, v and a there; the Joule term's
// rows, sqrt(2 w r_i) J_i per node and joint, are stacked (kept for ChordGradient) and their
// product formed once; the friction term touches only the directions that move joint i.
void PolishModel(const Planner& planner, PlannerWorkspace* ws, const Prediction& at) noexcept {
  PolishWorkspace& p = ws->polish;
  EnergyScoreWorkspace& s = ws->score;
  const dynamics::Model& model = planner.model();
  const EnergyScore& score = planner.polish_score();
  const PolishDirections& dirs = planner.polish_directions();
  const int n = model.nv(), basis = dirs.basis(), span = dirs.num_span();
  const int nodes = score.num_nodes(), first = planner.polish_column();
  const ocp::Task& task = ws->task;
  const double tf = task.tf;
  p.normal.setZero();
  p.gradient.setZero();
  for (int g = 0; g < nodes; ++g) {
    const int col = first + g;
    const ocp::Derivatives2 h = ocp::CubicBlend(score.nodes()(g));
    s.q = task.q0 + h.value * (task.qf - task.q0) + at.y.col(col);
    s.v = ((task.qf - task.q0) * h.d1 + at.dy.col(col)) / tf;
    s.a = ((task.qf - task.q0) * h.d2 + at.ddy.col(col)) / (tf * tf);
    dynamics::ComputeRneaDerivatives(model, s.data, s.q, s.v, s.a);
    const Eigen::MatrixXd &dq = s.data.dtau_dq, &dv = s.data.dtau_dv, &mass = s.data.M;
    NodeDirections(planner, ws, col);
    for (int j = 0; j < n; ++j) {
      p.jac.col(j) =
          dq.col(j) * p.dir_q(j, j) + dv.col(j) * p.dir_v(j, j) + mass.col(j) * p.dir_a(j, j);
    }
    for (int e = n; e < n + span; ++e) {
      p.jac.col(e).noalias() = dq * p.dir_q.col(e);
      p.jac.col(e).noalias() += dv * p.dir_v.col(e);
      p.jac.col(e).noalias() += mass * p.dir_a.col(e);
    }
    for (int j = 0, e = n + span; j < n; ++j) {
      for (int k = 0; k < basis; ++k, ++e) {
        p.jac.col(e) =
            dq.col(j) * p.dir_q(j, e) + dv.col(j) * p.dir_v(j, e) + mass.col(j) * p.dir_a(j, e);
      }
    }
    const double w = score.weights()(g) * tf;
    for (int i = 0; i < n; ++i) {
      const dynamics::Actuator& act = model.actuators[i];
      const int r = n * g + i;
      p.rows.row(r) = std::sqrt(2.0 * w * act.r) * p.jac.row(i);
      p.rows_t.col(r) = p.rows.row(r).transpose();
      p.gradient.noalias() += (s.data.tau(i) * 2.0 * w * act.r) * p.jac.row(i).transpose();
      const double hv = 2.0 * w * AddFrictionGradient(act, i, s.v(i), w, &p);
      const int* moving = p.moving.row(i).data();
      for (int x = 0; x < static_cast<int>(p.moving.cols()); ++x) {
        const double ve = p.dir_v(i, moving[x]);
        for (int y = 0; y <= x; ++y)
          p.normal(moving[x], moving[y]) += hv * ve * p.dir_v(i, moving[y]);
      }
    }
  }
  // normal += rows^T rows (rows_t holds rows^T column-major; the product in matmul.h's kernel).
  const int m = dirs.size(), stacked = n * nodes;
  MatMul(p.rows_t.data(), m, p.rows.data(), static_cast<int>(p.rows.rows()), p.product.data(), m, m,
         stacked, m);
  p.normal.triangularView<Eigen::Lower>() += p.product;
}

// The chord step's gradient: the score's gradient at the last accepted combination (its nodes'
// torques and velocities in ws->polish.torques, velocities) with the Jacobian of the last
// PolishModel, g = rows^T (sqrt(2 w r_i) u_i) + the friction term at the new velocities.
void ChordGradient(const Planner& planner, PlannerWorkspace* ws) noexcept {
  PolishWorkspace& p = ws->polish;
  const dynamics::Model& model = planner.model();
  const EnergyScore& score = planner.polish_score();
  const int n = model.nv(), nodes = score.num_nodes(), first = planner.polish_column();
  const double tf = ws->task.tf;
  for (int g = 0; g < nodes; ++g) {
    const double w = score.weights()(g) * tf;
    for (int i = 0; i < n; ++i) {
      p.joule(n * g + i) = std::sqrt(2.0 * w * model.actuators[i].r) * p.torques(i, g);
    }
  }
  p.gradient.noalias() = p.rows_t * p.joule;
  for (int g = 0; g < nodes; ++g) {
    NodeDirections(planner, ws, first + g);
    const double w = score.weights()(g) * tf;
    for (int i = 0; i < n; ++i) {
      AddFrictionGradient(model.actuators[i], i, p.velocities(i, g), w, &p);
    }
  }
}

// The score of ws->polish.combination; its nodes' torques and velocities into trial_torques and
// trial_velocities.
double ScoreCombinationNow(const Planner& planner, PlannerWorkspace* ws) noexcept {
  PolishWorkspace& p = ws->polish;
  return planner.polish_score().Score(ws->task, ws->task_potential, &p.combination, true,
                                      &ws->score, planner.polish_column(), &p.trial_torques,
                                      &p.trial_velocities);
}

}  // namespace

PolishWorkspace::PolishWorkspace(const PolishDirections& directions, int nv, int candidates,
                                 int capacity, int nodes)
    : combination(nv, capacity) {
  const int m = directions.size(), span = directions.num_span(), k_max = directions.basis();
  for (Eigen::MatrixXd* d : {&dir_q, &dir_v, &dir_a, &jac}) d->setZero(nv, m);
  rows.resize(static_cast<Eigen::Index>(nv) * nodes, m);
  rows_t.resize(m, static_cast<Eigen::Index>(nv) * nodes);
  product.resize(m, m);
  moving.resize(nv, 1 + span + k_max);
  for (int i = 0; i < nv; ++i) {
    int x = 0;
    moving(i, x++) = i;
    for (int e = nv; e < nv + span; ++e) moving(i, x++) = e;
    for (int k = 0; k < k_max; ++k) moving(i, x++) = nv + span + i * k_max + k;
  }
  basis = Eigen::MatrixXd::Zero(nv, k_max);
  for (Eigen::MatrixXd* t : {&torques, &velocities, &trial_torques, &trial_velocities}) {
    t->setZero(nv, nodes);
  }
  joule.resize(static_cast<Eigen::Index>(nv) * nodes);
  normal.resize(m, m);
  factor.resize(m, m);
  gradient.resize(m);
  step = Eigen::VectorXd::Zero(m);
  trial.resize(m);
  scale = Eigen::VectorXd::Ones(nv);
  weight = Eigen::VectorXd::Zero(candidates);
}

namespace {

// The combination's candidate part, diag(1 + a) r_b + sum_k w_k (r_k - r_b), over the first
// `count` columns and `num_parts` of y, dy, ddy.
void CombineCandidates(const Planner& planner, PlannerWorkspace* ws, int count,
                       int num_parts) noexcept {
  const PolishWorkspace& p = ws->polish;
  const std::vector<Prediction>& c = ws->prediction->candidates;
  Prediction& out = ws->polish.combination;
  const int b = ws->result.best;
  for (int r = 0; r < num_parts; ++r) {
    Eigen::MatrixXd Prediction::*part = kParts[r];
    Eigen::MatrixXd& o = out.*part;
    o.leftCols(count) = p.scale.asDiagonal() * (c[b].*part).leftCols(count);
    for (int k = 0; k < planner.num_candidates(); ++k) {
      if (k == b || p.weight(k) == 0.0) continue;
      o.leftCols(count) +=
          p.weight(k) * ((c[k].*part).leftCols(count) - (c[b].*part).leftCols(count));
    }
  }
}

}  // namespace

void CombinePolished(const Planner& planner, PlannerWorkspace* ws, const double* xi, int count,
                     PredictionParts parts_wanted) noexcept {
  const PolishWorkspace& p = ws->polish;
  Prediction& out = ws->polish.combination;
  const int basis = planner.polish_directions().basis();
  const int num_parts = parts_wanted == PredictionParts::kValues ? 1 : 3;
  CombineCandidates(planner, ws, count, num_parts);
  if (basis == 0 || p.basis.isZero(0.0)) return;
  double d[3][kMaxPolishBasis];
  for (int g = 0; g < count; ++g) {
    PolishBasis(xi[g], basis, d[0], d[1], d[2]);
    for (int r = 0; r < num_parts; ++r) {
      for (int k = 0; k < basis; ++k) (out.*kParts[r]).col(g) += d[r][k] * p.basis.col(k);
    }
  }
}

void CombinePolishedAtEvaluationPoints(const Planner& planner, PlannerWorkspace* ws,
                                       int count) noexcept {
  const PolishWorkspace& p = ws->polish;
  const PolishDirections& dirs = planner.polish_directions();
  CombineCandidates(planner, ws, count, 3);
  if (dirs.basis() == 0 || p.basis.isZero(0.0)) return;
  for (int r = 0; r < 3; ++r) {
    (ws->polish.combination.*kParts[r]).leftCols(count).noalias() +=
        p.basis * dirs.table(r).leftCols(count);
  }
}

void PolishDirections::Tabulate(const Eigen::VectorXd& xi) {
  for (Eigen::MatrixXd& t : table_) t.resize(basis_, xi.size());
  double d[3][kMaxPolishBasis];
  for (Eigen::Index g = 0; g < xi.size(); ++g) {
    PolishBasis(xi(g), basis_, d[0], d[1], d[2]);
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < basis_; ++k) table_[r](k, g) = d[r][k];
    }
  }
}

void PolishBest(const Planner& planner, PlannerWorkspace* ws) noexcept {
  PlanResult& res = ws->result;
  PolishWorkspace& p = ws->polish;
  const int planned = planner.planned_points();
  if (planner.polish_column() > 0) {
    // The polish's own rule: the best candidate (every candidate, when they are directions) at
    // its nodes, and the best candidate's score there, the one the steps must beat.
    const int first = planner.polish_column(), count = planner.polish_score().num_nodes();
    const double* xi = planner.evaluation_points().data() + first;
    if (planner.polish_directions().span()) {
      planner.predictor().EvaluateAll(xi, count, ws->prediction.get(), first);
    } else {
      planner.predictor().EvaluateOne(res.best, xi, count, ws->prediction.get(), first);
    }
    res.energy_j = planner.polish_score().Score(ws->task, ws->task_potential,
                                                &ws->prediction->candidates[res.best], true,
                                                &ws->score, first);
    res.unpolished_energy_j = res.energy_j;
    if (!std::isfinite(res.energy_j)) return;
  }
  p.step.setZero();  // x: r(x) = r_b + sum_j x_j d_j, linear in x; x = 0 is the best candidate
  const bool relinearize = planner.options().polish_relinearize;
  bool full = true;  // whether this step forms the Gauss-Newton model (the first always does)
  for (int iteration = 0; iteration < planner.options().polish_iterations; ++iteration) {
    if (full) {
      PolishModel(planner, ws,
                  iteration == 0 ? ws->prediction->candidates[res.best] : p.combination);
      // A small ridge keeps the solve defined when directions coincide (equal members, say).
      p.factor = p.normal;
      p.factor.diagonal().array() += 1e-9 * std::max(p.normal.diagonal().maxCoeff(), 1e-300);
      Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(p.factor);  // L in factor's lower triangle
      if (llt.info() != Eigen::Success) break;
    } else {
      ChordGradient(planner, ws);  // the first model's matrix and Jacobian, the new torques
    }
    p.gradient = -p.gradient;
    p.factor.triangularView<Eigen::Lower>().solveInPlace(p.gradient);
    p.factor.triangularView<Eigen::Lower>().adjoint().solveInPlace(p.gradient);  // dx
    if (!p.gradient.allFinite()) break;
    bool improved = false;
    for (int attempt = 0; attempt < 3 && !improved; ++attempt, p.gradient *= 0.5) {
      p.trial = p.step + p.gradient;
      SetCombination(planner, ws, p.trial, planned);
      const double e = ScoreCombinationNow(planner, ws);
      if (std::isfinite(e) && e < res.energy_j) {
        res.energy_j = e;
        res.returned = Planner::kPolished;
        p.step = p.trial;
        p.torques.swap(p.trial_torques);  // the accepted combination's nodes
        p.velocities.swap(p.trial_velocities);
        improved = true;
      }
    }
    if (!improved && full) break;  // no gain from a fresh model ends the polish
    if (!improved) {
      // A chord step without gain: the next step forms the model anew at the kept combination
      // (the rejected trial is in p.combination).
      SetCombination(planner, ws, p.step, planned);
      full = true;
      continue;
    }
    full = relinearize;
  }
  // The kept step (the last trial may have been rejected).
  if (res.returned == Planner::kPolished) SetCombination(planner, ws, p.step, planned);
}

Eigen::VectorXd PolishGradient(const Planner& planner, PlannerWorkspace* ws) {
  if (!HoldsPlan(ws->result.status) || !planner.residual()) return {};
  const Eigen::VectorXd& points = planner.evaluation_points();
  // The predictions may hold other points (EvaluateCandidate).
  planner.predictor().EvaluateAll(points.data(), static_cast<int>(points.size()),
                                  ws->prediction.get());
  PolishModel(planner, ws, ws->prediction->candidates[ws->result.best]);
  Eigen::VectorXd g = ws->polish.gradient;
  if (ws->result.returned == Planner::kPolished)
    SetCombination(planner, ws, ws->polish.step, AllPoints(planner));
  return g;
}

Eigen::VectorXd PolishChordGradient(const Planner& planner, PlannerWorkspace* ws,
                                    const Eigen::VectorXd& x) {
  if (!HoldsPlan(ws->result.status) || !planner.residual() ||
      x.size() != planner.polish_directions().size()) {
    return {};
  }
  PolishWorkspace& p = ws->polish;
  const Eigen::VectorXd& points = planner.evaluation_points();
  planner.predictor().EvaluateAll(points.data(), static_cast<int>(points.size()),
                                  ws->prediction.get());
  PolishModel(planner, ws, ws->prediction->candidates[ws->result.best]);
  SetCombination(planner, ws, x, AllPoints(planner));
  ScoreCombinationNow(planner, ws);
  p.torques.swap(p.trial_torques);
  p.velocities.swap(p.trial_velocities);
  ChordGradient(planner, ws);
  Eigen::VectorXd g = p.gradient;
  if (ws->result.returned == Planner::kPolished)
    SetCombination(planner, ws, p.step, AllPoints(planner));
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
  SetCombination(planner, ws, x, AllPoints(planner));
  const double e = ScoreCombinationNow(planner, ws);
  if (ws->result.returned == Planner::kPolished)
    SetCombination(planner, ws, ws->polish.step, AllPoints(planner));
  return e;
}

}  // namespace ecotraj::learning
