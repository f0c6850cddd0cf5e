#include "ecotraj/learning/planner/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <vector>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/learning/planner/candidate_trajectory.h"
#include "ecotraj/learning/planner/ensemble_predictor.h"
#include "ecotraj/learning/planner/gp_sample_paths.h"
#include "ecotraj/learning/quintic_hermite.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::learning {
namespace {

// Throws, before anything is built from them, for options the planner cannot use, a regressor
// without parts (`empty`: the ensemble's members, the GP's joints) and one trained for another
// robot.
template <typename Regressor>
void CheckInputs(const dynamics::Model& model, const Regressor& regressor, bool empty,
                 const char* no_parts, const PlannerOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InvalidArgument("invalid planner options: " + why);
  if (empty) throw InvalidArgument(no_parts);
  if (regressor.robot != model.name || regressor.nv() != model.nv()) {
    std::ostringstream os;
    os << "the model was trained for the " << regressor.robot << " (" << regressor.nv()
       << " joints), not the " << model.name << " (" << model.nv() << " joints)";
    throw InvalidArgument(os.str());
  }
}

std::shared_ptr<const CandidatePredictor> EnsembleCandidates(const dynamics::Model& model,
                                                             const NnEnsemble& ensemble,
                                                             const PlannerOptions& options) {
  CheckInputs(model, ensemble, ensemble.members.empty(), "the ensemble has no members", options);
  return std::make_shared<EnsemblePredictor>(ensemble, options.float32);
}

std::shared_ptr<const CandidatePredictor> GpCandidates(const dynamics::Model& model,
                                                       const GpRegressor& gp,
                                                       const PlannerOptions& options) {
  CheckInputs(model, gp, gp.joints.empty(), "the GP has no joints", options);
  return std::make_shared<GpSamplePaths>(gp, options.samples, options.prior_features, options.seed);
}

// The polish's rule: its own with polish_intervals > 0, else the score's.
int PolishIntervals(const PlannerOptions& options) {
  return options.polish_intervals > 0 ? options.polish_intervals : options.score_intervals;
}

}  // namespace

Planner::Planner(const dynamics::Model& model, const NnEnsemble& ensemble,
                 const PlannerOptions& options)
    : Planner(model, EnsembleCandidates(model, ensemble, options), options) {}

Planner::Planner(const dynamics::Model& model, const GpRegressor& gp, const PlannerOptions& options)
    : Planner(model, GpCandidates(model, gp, options), options) {}

Planner::Planner(const dynamics::Model& model, std::shared_ptr<const CandidatePredictor> predictor,
                 const PlannerOptions& options)
    : options_(options),
      predictor_(std::move(predictor)),
      residual_(predictor_->target() == TargetKind::kResidual),
      score_(model, options.score_intervals),
      polish_score_(model, PolishIntervals(options)),
      polish_(model.nv(), predictor_->num_candidates(), options.polish_basis,
              options.polish_candidates) {
  const Eigen::VectorXd& nodes = score_.nodes();
  if (options_.output_rate_hz > 0.0) {
    output_capacity_ =
        static_cast<int>(std::ceil(options_.output_rate_hz * options_.max_duration_s)) + 2;
  }
  std::vector<double> points(nodes.data(), nodes.data() + nodes.size());
  points.push_back(0.0);
  points.push_back(1.0);
  // The polish rule's nodes, unless it is the score's (then the polish reads the score nodes).
  const bool own_rule = polishes() && PolishIntervals(options_) != options_.score_intervals;
  if (own_rule) {
    polish_column_ = static_cast<int>(points.size());
    const Eigen::VectorXd& p = polish_score_.nodes();
    points.insert(points.end(), p.data(), p.data() + p.size());
  }
  planned_points_ = static_cast<int>(points.size());
  if (options_.output_rate_hz > 0.0 && !options_.exact_output) {
    std::vector<double> sorted = points;
    std::sort(sorted.begin(), sorted.end());
    const int finest = std::max(options_.score_intervals, own_rule ? PolishIntervals(options_) : 0);
    const double end_interval = 1.0 / finest;
    for (size_t j = 0; j + 1 < sorted.size(); ++j) {
      // The nodes lie strictly inside their intervals: a gap is in an end interval or not.
      if (sorted[j + 1] <= end_interval || sorted[j] >= 1.0 - end_interval) {
        points.push_back(0.5 * (sorted[j] + sorted[j + 1]));
      }
    }
  }
  const int evaluated = static_cast<int>(points.size());
  eval_xi_ = Eigen::Map<const Eigen::VectorXd>(points.data(), evaluated);
  capacity_ = std::max(evaluated, output_capacity_);
  // Knots: the evaluation points in increasing order.
  knot_col_.resize(evaluated);
  for (int j = 0; j < evaluated; ++j) knot_col_(j) = j;
  std::sort(knot_col_.data(), knot_col_.data() + evaluated,
            [&](int a, int b) { return points[a] < points[b]; });
  knot_xi_.resize(evaluated);
  for (int j = 0; j < evaluated; ++j) knot_xi_(j) = points[knot_col_(j)];
  polish_.Tabulate(eval_xi_);
}

PlannerWorkspace::PlannerWorkspace(const Planner& planner)
    : prediction(planner.predictor().MakeWorkspace(planner.capacity())),
      score(planner.model()),
      polish(planner.polish_directions(), planner.model().nv(), planner.num_candidates(),
             planner.capacity(), planner.polish_score().num_nodes()),
      xi(planner.capacity()),
      q(planner.model().nv(), 2),
      v(planner.model().nv(), 2),
      a(planner.model().nv(), 2),
      owner(&planner.predictor()) {
  const int n = planner.model().nv(), nodes = planner.score().num_nodes();
  const int output = planner.output_capacity();
  task.q0 = Eigen::VectorXd::Zero(n);
  task.qf = Eigen::VectorXd::Zero(n);
  task.tf = 1.0;
  result.energies.resize(planner.num_candidates());
  result.node_t.resize(nodes);
  result.node_std.resize(n, nodes);
  result.t.resize(output);
  result.q.resize(n, output);
  result.v.resize(n, output);
  result.a.resize(n, output);
}

PlannerWorkspace::~PlannerWorkspace() = default;
PlannerWorkspace::PlannerWorkspace(PlannerWorkspace&&) noexcept = default;
PlannerWorkspace& PlannerWorkspace::operator=(PlannerWorkspace&&) noexcept = default;

std::string Planner::CandidateName(int candidate) const {
  return candidate == kPolished ? "polished" : predictor_->CandidateName(candidate);
}

std::string Planner::ReturnedName(const PlanResult& result) const {
  if (result.returned == kPolished) {
    return "polished " + predictor_->CandidateName(std::max(0, result.best));
  }
  return predictor_->CandidateName(result.returned);
}

bool Planner::ValidTask(const ocp::Task& task) const noexcept {
  const dynamics::Model& m = model();
  const int n = m.nv();
  if (task.q0.size() != n || task.qf.size() != n) return false;
  if (!std::isfinite(task.tf) || !(task.tf > 0.0)) return false;
  for (int i = 0; i < n; ++i) {
    const dynamics::JointLimits& l = m.limits[i];
    for (double q : {task.q0(i), task.qf(i)}) {
      if (!std::isfinite(q) || q < l.lower || q > l.upper) return false;
    }
  }
  if (options_.output_rate_hz > 0.0 && task.tf > options_.max_duration_s) return false;
  return true;
}

std::string Planner::DescribeInvalidTask(const ocp::Task& task) const {
  std::string why;
  if (!ocp::CheckTask(model(), task, &why)) return why;
  if (options_.output_rate_hz > 0.0 && task.tf > options_.max_duration_s) {
    std::ostringstream os;
    os << "tf = " << task.tf << " s is longer than the planner's output capacity of "
       << options_.max_duration_s << " s";
    return os.str();
  }
  return "";
}

PlanStatus Planner::Plan(const ocp::Task& task, PlannerWorkspace* ws) const noexcept {
  const auto start = std::chrono::steady_clock::now();
  if (ws == nullptr || ws->owner != predictor_.get()) return PlanStatus::kWrongWorkspace;
  PlanResult& res = ws->result;
  res.best = -1;
  res.points = 0;
  res.limits.checked = false;  // CheckPlanLimits checks the new plan (clear keeps the capacity)
  res.limits.active.clear();
  if (!ValidTask(task)) return res.status = PlanStatus::kInvalidTask;
  ws->task.q0 = task.q0;
  ws->task.qf = task.qf;
  ws->task.tf = task.tf;
  const double tf = task.tf;
  const int n = model().nv();
  const int nodes = score_.num_nodes();
  const int candidates = predictor_->num_candidates();
  const int evaluated = static_cast<int>(eval_xi_.size());
  PredictorWorkspace& pw = *ws->prediction;

  predictor_->SetTask(ws->task, &pw);
  // Every candidate at the score nodes and both ends (columns nodes, nodes + 1); the output
  // midpoints only serve the returned trajectory, evaluated when it is known.
  const int scored = nodes + 2;
  ws->xi.head(evaluated) = eval_xi_;
  predictor_->EvaluateAll(ws->xi.data(), scored, &pw);
  res.node_t = score_.nodes() * tf;

  // Scores: the prior and every candidate.
  ws->task_potential = score_.TaskPotential(ws->task, &ws->score);
  res.prior_energy_j = score_.Score(ws->task, ws->task_potential, nullptr, residual_, &ws->score);
  bool finite = std::isfinite(res.prior_energy_j);
  for (int c = 0; c < candidates; ++c) {
    const double energy =
        score_.Score(ws->task, ws->task_potential, &pw.candidates[c], residual_, &ws->score);
    finite = finite && std::isfinite(energy);
    res.energies(c) = energy;
  }
  if (!finite) return res.status = PlanStatus::kNumericalFailure;

  predictor_->StdDev(ws->xi.data(), nodes, &pw, res.node_std);
  res.uncertainty = std::sqrt(res.node_std.squaredNorm() / (static_cast<double>(n) * nodes));

  Eigen::Index best = 0;
  res.energies.minCoeff(&best);
  res.best = static_cast<int>(best);
  res.energy_j = res.energies(best);
  res.mean_energy_j = res.energies(0);
  res.candidate_energy_j = res.energy_j;
  res.unpolished_energy_j = res.energy_j;
  res.returned = res.best;
  res.status = PlanStatus::kOk;  // the polish's functions read it
  if (polishes()) {
    PolishBest(*this, ws);
    if (!std::isfinite(res.energy_j)) return res.status = PlanStatus::kNumericalFailure;
  }
  res.saving = (res.prior_energy_j - res.energy_j) / std::abs(res.prior_energy_j);
  if (evaluated > planned_points_) {
    // The midpoints: the returned candidate, or what the polished combination is made of (the
    // best candidate, and the others when they are polish directions).
    const int one = res.returned == kPolished ? res.best : res.returned;
    const int first = planned_points_, count = evaluated - planned_points_;
    if (res.returned == kPolished && polish_.span()) {
      predictor_->EvaluateAll(ws->xi.data() + first, count, &pw, first);
    } else {
      predictor_->EvaluateOne(one, ws->xi.data() + first, count, &pw, first);
    }
    if (res.returned == kPolished) CombinePolishedAtEvaluationPoints(*this, ws, evaluated);
  }

  // Boundary conditions of the returned trajectory, from its evaluation at xi = 0 and 1.
  const Prediction& returned =
      res.returned == kPolished ? ws->polish.combination : pw.candidates[res.returned];
  ws->q = returned.y.middleCols(nodes, 2);
  ws->v = returned.dy.middleCols(nodes, 2);
  ws->a = returned.ddy.middleCols(nodes, 2);
  PredictionToTrajectory(ws->task, residual_, ws->xi.data() + nodes, 2, ws->q, ws->v, ws->a);
  res.boundary_error =
      std::max({(ws->q.col(0) - ws->task.q0).cwiseAbs().maxCoeff(),
                (ws->q.col(1) - ws->task.qf).cwiseAbs().maxCoeff(),
                ws->v.col(0).cwiseAbs().maxCoeff(), ws->v.col(1).cwiseAbs().maxCoeff()});

  if (options_.output_rate_hz > 0.0) Output(ws, returned);
  res.plan_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res.status;
}

void Planner::Output(PlannerWorkspace* ws, const Prediction& returned) const noexcept {
  PlanResult& res = ws->result;
  const double tf = ws->task.tf;
  const double rate = options_.output_rate_hz;
  const int steps = std::max(1, static_cast<int>(std::ceil(tf * rate - 1e-9)));
  res.points = steps + 1;
  for (int k = 0; k <= steps; ++k) res.t(k) = k == steps ? tf : k / rate;
  auto q = res.q.leftCols(res.points), v = res.v.leftCols(res.points),
       a = res.a.leftCols(res.points);
  if (options_.exact_output) {
    EvaluateCandidate(*this, ws, res.returned, res.t.data(), res.points, q, v, a);
    return;
  }
  // xi of the output points into ws->xi (the knots' own values are kept in knot_xi_).
  for (int k = 0; k < res.points; ++k) ws->xi(k) = std::min(1.0, res.t(k) / tf);
  ws->xi(res.points - 1) = 1.0;
  QuinticHermite(knot_xi_.data(), knot_col_.data(), static_cast<int>(knot_xi_.size()), returned.y,
                 returned.dy, returned.ddy, ws->xi.data(), res.points, q, v, a);
  PredictionToTrajectory(ws->task, residual_, ws->xi.data(), res.points, q, v, a);
}

}  // namespace ecotraj::learning
