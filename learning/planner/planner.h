// The real-time planner: a learned regressor turns a task (q0, qf, tf) into candidate
// trajectories (candidate_predictor.h), each is scored by its energy (energy_score.h), and the
// lowest-energy one is returned with the regressor's uncertainty (the paper's planner), then
// polished by Gauss-Newton steps on the energy (polish.h; PlannerOptions::polish_iterations).
//
//   trajectory   residual models: q(t) = p(t) + r(t / tf), p the cubic prior (ocp/prior.h), so
//                q(0) = q0, q(tf) = qf, v(0) = v(tf) = 0 for every candidate by construction.
//                Naive models (the ablation) predict q itself and carry no such guarantee.
//   evaluation   every candidate at the score nodes and xi = 0 and 1; with a polish on its own
//                rule (PlannerOptions::polish_intervals) the best candidate (every candidate
//                with polish_candidates) at that rule's nodes; then (interpolated output only)
//                the returned trajectory alone (its candidate, or what its polish combines) at
//                the midpoints between consecutive points in the first and last interval of the
//                finer rule, where the residual, growing from s(0) = s'(0) = 0, bends most. The
//                output (PlanResult::q, v, a) interpolates these evaluation points.
//   uncertainty  the regressor's standard deviation at the score nodes (per joint, rad); the
//                scalar summary is its root mean square over nodes and joints.
//
// Model / workspace: a Planner is immutable after construction and may be shared by threads;
// each thread plans into its own PlannerWorkspace (made from the planner):
//
//     const Planner planner(robot.model, ensemble, options);   // throws for bad input
//     PlannerWorkspace ws(planner);                              // allocates
//     if (planner.Plan(task, &ws) == PlanStatus::kOk) use(ws.result);   // allocates nothing
//
// Plan never throws and allocates nothing; bad tasks get a status. The refine step (refine.h),
// the candidates as trajectories (candidate_trajectory.h) and model files (model_loading.h)
// are outside the real-time path.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "ecotraj/dynamics/model.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/planner/candidate_predictor.h"
#include "ecotraj/learning/planner/energy_score.h"
#include "ecotraj/learning/planner/plan_result.h"
#include "ecotraj/learning/planner/planner_options.h"
#include "ecotraj/learning/planner/polish.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::ocp {
class OracleWorkspace;
}  // namespace ecotraj::ocp

namespace ecotraj::learning {

struct PlannerWorkspace;

class Planner {
 public:
  /// Candidate index of the polished trajectory (PlanResult::returned); the candidates are
  /// 0 .. num_candidates() - 1.
  static constexpr int kPolished = -2;

  /// `model` must outlive the planner (it is referenced, not copied); the regressor is copied.
  /// Throws InvalidArgument for invalid options, an empty regressor, or a regressor trained
  /// for another robot or joint count (the message names both).
  Planner(const dynamics::Model& model, const NnEnsemble& ensemble,
          const PlannerOptions& options = {});
  Planner(const dynamics::Model& model, const GpRegressor& gp, const PlannerOptions& options = {});
  Planner(const dynamics::Model&& model, const NnEnsemble& ensemble,
          const PlannerOptions& options = {}) = delete;
  Planner(const dynamics::Model&& model, const GpRegressor& gp,
          const PlannerOptions& options = {}) = delete;

  /// Plans `task` into ws->result (valid until the next Plan on ws). Allocates nothing, never
  /// throws. On kInvalidTask, DescribeInvalidTask says what is wrong (that call allocates).
  PlanStatus Plan(const ocp::Task& task, PlannerWorkspace* ws) const noexcept;
  std::string DescribeInvalidTask(const ocp::Task& task) const;

  const dynamics::Model& model() const { return score_.model(); }
  const PlannerOptions& options() const { return options_; }
  bool residual() const { return residual_; }  ///< false for the naive (ablation) models
  int num_candidates() const { return predictor_->num_candidates(); }
  /// "mean", "member 3", "sample 7"; "polished" for kPolished.
  std::string CandidateName(int candidate) const;
  /// The name of what a plan returned: its candidate's, or "polished " and the best one's.
  std::string ReturnedName(const PlanResult& result) const;

  /// The concepts the planner is built from (for the functions of candidate_trajectory.h,
  /// polish.h, and diagnostics).
  const CandidatePredictor& predictor() const { return *predictor_; }
  const EnergyScore& score() const { return score_; }
  /// The rule the polish works on (the score's own rule, or PlannerOptions::polish_intervals),
  /// its nodes in the evaluation points' columns [polish_column(), + its num_nodes()).
  const EnergyScore& polish_score() const { return polish_score_; }
  int polish_column() const { return polish_column_; }
  /// Whether plans are polished (a residual model and polish_iterations > 0).
  bool polishes() const { return options_.polish_iterations > 0 && residual_; }
  const PolishDirections& polish_directions() const { return polish_; }
  /// The evaluation points (xi): the score nodes, then 0 and 1, then the polish rule's nodes
  /// (when it is not the score's), then the output midpoints.
  const Eigen::VectorXd& evaluation_points() const { return eval_xi_; }
  /// The evaluation points before the output midpoints: what a plan evaluates before it knows
  /// the returned trajectory.
  int planned_points() const { return planned_points_; }
  /// Columns of every workspace buffer: the evaluation points or the output samples.
  int capacity() const { return capacity_; }
  int output_capacity() const { return output_capacity_; }

 private:
  Planner(const dynamics::Model& model, std::shared_ptr<const CandidatePredictor> predictor,
          const PlannerOptions& options);
  bool ValidTask(const ocp::Task& task) const noexcept;
  void Output(PlannerWorkspace* ws, const Prediction& returned) const noexcept;

  PlannerOptions options_;
  std::shared_ptr<const CandidatePredictor> predictor_;  // shared by copies (immutable)
  bool residual_;
  EnergyScore score_, polish_score_;
  PolishDirections polish_;
  int polish_column_ = 0, planned_points_ = 0;
  int capacity_ = 0, output_capacity_ = 0;
  // The evaluation points, and the same sorted (the interpolation knots) with their columns.
  Eigen::VectorXd eval_xi_, knot_xi_;
  Eigen::VectorXi knot_col_;
};

/// The per-thread buffers of a Planner (like dynamics::Data for a dynamics::Model): made once,
/// reused by every Plan. Plan writes every member; read them after a plan. Not to be resized.
struct PlannerWorkspace {
  /// Sized for `planner` (and its copies); allocates.
  explicit PlannerWorkspace(const Planner& planner);
  ~PlannerWorkspace();
  PlannerWorkspace(PlannerWorkspace&&) noexcept;
  PlannerWorkspace& operator=(PlannerWorkspace&&) noexcept;

  PlanResult result;            ///< of the last Plan
  ocp::Task task;               ///< the last valid task planned (the predictions' task)
  double task_potential = 0.0;  ///< V(qf) - V(q0) of `task`, J
  /// Every candidate's prediction at the points of the last evaluation (after Plan: every
  /// candidate at the score nodes and ends, the returned one's parts at the midpoints too).
  std::unique_ptr<PredictorWorkspace> prediction;
  EnergyScoreWorkspace score;
  PolishWorkspace polish;
  Eigen::VectorXd xi;           ///< scratch: the points being evaluated (capacity)
  Eigen::MatrixXd q, v, a;      ///< scratch: n x 2 (the returned trajectory's ends)
  const void* owner = nullptr;  ///< identifies the planner it was made for
  /// The oracle's problem kept for Refine (refine.h), made by the first refine; Plan never
  /// touches it.
  std::unique_ptr<ocp::OracleWorkspace> refine;
};

}  // namespace ecotraj::learning
