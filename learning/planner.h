// The real-time planner: a learned regressor turns a task into candidate trajectories, each is
// scored by its energy, and the lowest-energy one is returned with the regressor's uncertainty
// (the paper's planner), then polished by Gauss-Newton steps on the energy around it
// (PlannerOptions::polish_iterations; on by default, 0 turns it off).
//
//   candidates   NN ensemble: the ensemble mean (index 0) and every member (1..M).
//                GP: the posterior mean (index 0) and `samples` posterior sample functions.
//   trajectory   residual models: q(t) = p(t) + r(t / tf), p the cubic prior (ocp/prior.h), so
//                q(0) = q0, q(tf) = qf, v(0) = v(tf) = 0 for every candidate by construction.
//                Naive models (the ablation) predict q itself and carry no such guarantee.
//   score        E = int_0^tf sum r_i u_i^2 + v_i u_i dt, u by inverse dynamics, evaluated
//                through the oracle's energy identity (min_energy_problem.h):
//                E = int (u^T R u + v^T tau_friction) dt + V(q(tf)) - V(q(0)) + T(tf) - T(0),
//                V the potential energy (int v^T g dt exactly) and T the kinetic energy (0 at
//                both ends for residual models), the integral by the quadrature rule of the
//                oracle's energy evaluator (ocp/energy.h): `score_intervals` intervals of 8
//                Gauss-Legendre nodes over [0, tf]. Exact integration gives the same E; the
//                identity drops the zero-mean term v^T (M a + C v), which a coarse rule resolves
//                worst for candidates with fast wiggles. The cubic prior is scored the same way.
//   polish       beyond the paper: r = r_best + sum_j x_j d_j over the directions d_j = each
//                joint's part of r_best, s(xi) P_k(2 xi - 1) per joint, and optionally
//                r_k - r_best for the other candidates; x from the Gauss-Newton model of the score
//                built from the inverse-dynamics derivatives at the score nodes, kept only when it
//                scores lower. Every direction vanishes with its derivative at xi = 0 and 1.
//   output       the returned trajectory at any rate, by quintic Hermite interpolation of the
//                prediction at the evaluation points (PlannerOptions::exact_output).
//   uncertainty  ensemble standard deviation across members, or the GP posterior standard
//                deviation, at the score nodes (per joint, rad); the scalar summary is the root
//                mean square over nodes and joints.
//
// GP posterior samples are functions of the input, drawn once from `seed` when the planner is
// built, by pathwise conditioning of a prior sample (Wilson et al. 2020):
//     f_s(x) = g_s(x) + k(x, Z) Kmm^-1 (u_s - g_s(Z)),   u_s ~ q(u),
// g_s(x) = s(xi) h_s(x) a prior draw with h_s from `prior_features` random Fourier features of
// the RBF part. They are smooth with exact xi-derivatives, vanish with their first derivative at
// xi = 0 and 1 (every term carries s), and their spread approaches the full posterior variance
// as the feature count grows (far from the data it is the prior's). With prior_features = 0 the
// samples are the inducing part only, k(x, Z) Kmm^-1 u_s, whose spread k_xm Sigma^-1 k_mx
// vanishes far from the inducing points. The reported standard deviation is always the exact
// posterior one.
//
// Real time: after construction Plan() allocates nothing, throws nothing, and returns a status
// for bad input (sizes, NaN, tf <= 0, joints outside their limits, a model for another robot).
// A Planner is not thread-safe; use one per thread. Refine() (warm-starting the oracle from the
// returned trajectory) is outside the real-time path: it runs Ceres and allocates.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "ecotraj/dynamics/model.h"
#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/ocp/min_energy_problem.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::learning {

struct PlannerOptions {
  int samples = 10;            ///< GP posterior samples (ignored for ensembles); >= 0
  unsigned seed = 1;           ///< draws the GP sample functions
  int prior_features = 32;     ///< random Fourier features per GP prior sample; >= 0
  int score_intervals = 4;     ///< Gauss intervals (8 nodes each) of the energy score; >= 1
  double output_rate_hz = 0;   ///< > 0: the best candidate is sampled at this rate into the result
  double max_duration_s = 30;  ///< output capacity: tasks longer than this are refused when
                               ///< output_rate_hz > 0 (the buffers are sized from it)
  /// How the output samples are made. false: quintic Hermite interpolation (quintic_hermite.h)
  /// of the best candidate's prediction from its values and xi-derivatives at the evaluation
  /// points: the score nodes, xi = 0 and 1, and the midpoints between consecutive ones in the
  /// first and last score interval (50 points for 4 intervals), all computed for scoring anyway,
  /// so the output costs almost nothing at any rate. The ends, and so the boundary conditions,
  /// are reproduced exactly; elsewhere the output differs from the regressor by the
  /// interpolation error (`ecotraj reproduce` reports it per system). true: the regressor is
  /// evaluated at every output point (for the ensemble mean: every member), which at 50 Hz on
  /// the UR5e costs several times the scoring.
  bool exact_output = false;
  /// Beyond the paper: Gauss-Newton steps on the energy score around the best candidate,
  /// q = p + diag(1 + a) r_best + basis [+ sum_k b_k (r_k - r_best)] (a per joint, the basis
  /// below, b per other candidate with polish_candidates), from the inverse-dynamics derivatives
  /// at the score nodes. A step is
  /// kept when it scores lower (else halved, at most twice; no gain ends the iterations), so
  /// the returned trajectory never scores above the best candidate and keeps the boundary
  /// conditions (every direction vanishes with its derivative at both ends). Residual models
  /// only; 0 iterations return the best candidate as the paper does.
  int polish_iterations = 1;
  /// More directions for the polish, per joint: s(xi) P_k(2 xi - 1) for k < polish_basis (P_k
  /// the Legendre polynomials, s = xi^2 (1 - xi)^2, so the boundary conditions still hold).
  int polish_basis = 2;
  /// Whether the other candidates are polish directions too (r_k - r_best). Off by default:
  /// ensemble members trained on a few rows per trajectory differ by wiggles between their
  /// samples that the score's nodes do not resolve, and a step along them can lower the score
  /// while raising the energy (SCARA: 88 % of the OCP's saving without the polish, 94 % with it,
  /// 60 % with the members as directions); GP samples are smooth and gain about 1.5 points.
  bool polish_candidates = false;
  bool IsValid(std::string* error) const;
};

enum class PlanStatus {
  kOk,
  kInvalidTask,       ///< sizes, NaN, tf <= 0, a joint outside its limits, or tf too long
  kModelMismatch,     ///< the model is for another robot or joint count, or options are invalid
  kNumericalFailure,  ///< a non-finite prediction or energy
};
const char* PlanStatusName(PlanStatus status);

struct PlanResult {
  PlanStatus status = PlanStatus::kModelMismatch;
  int best = -1;                  ///< index of the lowest-score candidate (0 = the mean)
  Eigen::VectorXd energies;       ///< score of every candidate, J
  double candidate_energy_j = 0;  ///< score of the best candidate (the paper's planner)
  /// What Plan() returns: the best candidate, or (PlannerOptions::polish_iterations) its polished
  /// version when that scores lower (then returned == Planner::kPolished).
  int returned = -1;
  double energy_j = 0.0;        ///< score of the returned trajectory
  double mean_energy_j = 0.0;   ///< score of the mean (candidate 0)
  double prior_energy_j = 0.0;  ///< score of the cubic prior
  double saving = 0.0;          ///< (prior - energy_j) / |prior|
  double uncertainty = 0.0;     ///< RMS of the standard deviation over nodes and joints, rad
  double boundary_error = 0.0;  ///< max of |q(0)-q0|, |q(tf)-qf|, |v(0)|, |v(tf)| (returned)
  double plan_time_s = 0.0;     ///< wall time of Plan()
  Eigen::VectorXd node_t;       ///< the score nodes, s
  Eigen::MatrixXd node_std;     ///< n x nodes: standard deviation at the nodes, rad
  /// With output_rate_hz > 0: `points` samples of the returned trajectory at t = k / rate (the last
  /// exactly at tf) in the first `points` entries / columns (n x capacity matrices).
  int points = 0;
  Eigen::VectorXd t;
  Eigen::MatrixXd q, v, a;
};

/// Options of the refine step (beyond the paper): the oracle warm-started from the returned
/// trajectory.
struct RefineOptions {
  RefineOptions() { oracle.max_iterations = 10; }
  /// The oracle's settings; its budgets max_iterations (10 by default here) and
  /// max_solver_time_s stop the warm-started solve, whichever is met first.
  ocp::OracleOptions oracle;
};

class CandidatePredictor;  // internal (planner.cc)

class Planner {
 public:
  /// Index of the polished trajectory in CandidateTrajectory / EvaluateCandidate (see
  /// PlanResult::returned); the candidates are 0 .. num_candidates() - 1.
  static constexpr int kPolished = -2;

  /// The model must have been trained for `model` (same robot name and joint count); otherwise
  /// status() is kModelMismatch and Plan() returns it. Neither constructor throws for that.
  Planner(const dynamics::Model& model, const NnEnsemble& ensemble,
          const PlannerOptions& options = {});
  Planner(const dynamics::Model& model, const GpRegressor& gp, const PlannerOptions& options = {});
  ~Planner();
  Planner(Planner&&) noexcept;
  Planner& operator=(Planner&&) noexcept;

  /// kOk when the planner can plan; otherwise why not (and message()).
  PlanStatus status() const { return status_; }
  const std::string& message() const { return message_; }

  /// Plans the task; the result stays valid until the next call. Allocates nothing, never
  /// throws. On kInvalidTask, DescribeInvalidTask() says what is wrong (that call allocates).
  PlanStatus Plan(const ocp::Task& task) noexcept;
  const PlanResult& result() const { return result_; }
  std::string DescribeInvalidTask(const ocp::Task& task) const;

  int num_candidates() const;
  /// "mean", "member 3", "sample 7".
  std::string CandidateName(int candidate) const;
  bool residual() const;  ///< false for the naive (ablation) models
  const dynamics::Model& model() const { return model_; }
  const PlannerOptions& options() const { return options_; }

  /// A candidate of the last planned task as a trajectory (any sample rate), valid until the
  /// next Plan() and not thread-safe (it uses the planner's buffers).
  std::unique_ptr<ocp::Trajectory> CandidateTrajectory(int candidate) const;
  /// The cubic prior of the last planned task.
  const ocp::Task& task() const { return task_; }

  /// The refine step on the last plan's returned trajectory (allocates; not real-time).
  ocp::OracleSolution Refine(const dynamics::Robot& robot, const RefineOptions& options) const;

  /// The polish directions (PlannerOptions::polish_iterations): the joints' parts of the best
  /// candidate's residual, the other candidates minus it (with polish_candidates), and the
  /// basis (n each per degree).
  int num_polish_directions() const;
  int num_polish_span() const;  ///< of which the other candidates' (0 without polish_candidates)
  /// For tests and diagnostics (they allocate): the energy score of the last task's
  /// combination r_best + sum_j x_j d_j over the polish directions (NaN for a wrong size or no
  /// plan), and the score's analytic gradient at x = 0, which the polish uses.
  double ScoreCombination(const Eigen::VectorXd& x) const;
  Eigen::VectorXd PolishGradient() const;

  /// Evaluates candidate `c` of the last task at times t (n x count outputs). Allocates nothing
  /// for count up to the planner's capacity; used by CandidateTrajectory.
  void EvaluateCandidate(int c, const double* t, int count, Eigen::Ref<Eigen::MatrixXd> q,
                         Eigen::Ref<Eigen::MatrixXd> v, Eigen::Ref<Eigen::MatrixXd> a) const;

 private:
  void Init(const std::string& robot, int nv);
  bool ValidTask(const ocp::Task& task) const;
  // Energy score of prediction slot c (-1: the prior) for the last task.
  double Score(int c) const;
  // Slot of candidate c (kPolished: the slot after the candidates).
  int Slot(int c) const;
  // The polished combination of the last plan into its slot, at the first `count` points (xi:
  // where the candidates were evaluated).
  void Combine(const double* xi, int count) const;
  // Coefficients x (joint scales - 1, other candidates' weights, basis) into the combination and
  // its slot at the evaluation points.
  void SetCombination(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  // The polish's gradient_ and Gauss-Newton normal_ matrix around prediction slot `at`.
  void PolishModel(int at) const;
  // The Gauss-Newton steps of PlannerOptions::polish_iterations; update result_ when they help.
  void Polish();
  void AllocatePolish();
  // Prediction space (the regressor's output and its xi-derivatives, in place) to q, v, a of the
  // last task at the points xi.
  void ToTrajectory(const double* xi, int count, Eigen::Ref<Eigen::MatrixXd> q,
                    Eigen::Ref<Eigen::MatrixXd> v, Eigen::Ref<Eigen::MatrixXd> a) const;

  dynamics::Model model_;
  PlannerOptions options_;
  PlanStatus status_ = PlanStatus::kModelMismatch;
  bool residual_ = true;
  std::string message_;
  std::unique_ptr<CandidatePredictor> predictor_;
  PlanResult result_;
  ocp::Task task_;
  double task_potential_ = 0.0;  // V(qf) - V(q0) of task_
  // Score rule on [0, 1] and the capacity of the evaluation buffers.
  Eigen::VectorXd unit_nodes_, unit_weights_;
  int capacity_ = 0;
  // Evaluation points of every candidate: the score nodes, then xi = 0 and xi = 1; and the same
  // points sorted (the interpolation knots) with their columns.
  int evaluated_ = 0;
  Eigen::VectorXd eval_xi_, knot_xi_;
  Eigen::VectorXi knot_col_;
  mutable Eigen::MatrixXd pq_, pv_, pa_;  // n x capacity scratch for one candidate
  mutable Eigen::VectorXd xi_;
  struct DynamicsScratch;
  std::unique_ptr<DynamicsScratch> dyn_;
  // Polish: the step's directions at one node (n x m each), its normal equations and the
  // combination it found (joint scales, weights of the other candidates).
  mutable Eigen::MatrixXd dir_q_, dir_v_, dir_a_, jac_, rjac_, normal_, factor_;
  mutable Eigen::VectorXd gradient_, step_, trial_, polish_scale_, polish_weight_;
  mutable Eigen::MatrixXd polish_basis_;  // n x polish_basis coefficients
};

/// A model file of either kind, loaded and validated (nn_ensemble.h, gp_regressor.h).
struct AnyModel {
  std::string kind;  ///< "nn-ensemble" or "svgp"
  std::shared_ptr<NnEnsemble> ensemble;
  std::shared_ptr<GpRegressor> gp;
  const std::string& robot() const { return ensemble ? ensemble->robot : gp->robot; }
  TargetKind target() const;
};
/// Throws ModelFileError naming the file and the problem.
AnyModel LoadAnyModel(const std::string& path);
/// A planner for whichever regressor `model` holds.
Planner MakePlanner(const dynamics::Model& model, const AnyModel& regressor,
                    const PlannerOptions& options = {});

}  // namespace ecotraj::learning
