// The candidate predictors of the planner: a regressor evaluated for one task at batches of
// normalised times xi in [0, 1], as every candidate trajectory it offers.
//
// A predictor is a const model (shareable by threads); its per-thread buffers live in the
// PredictorWorkspace it makes. For candidate c the workspace holds a Prediction: the
// regressor's output (the residual r, or q itself for the naive models) and its first two
// xi-derivatives at the evaluation points, n x capacity each, column g at xi[g]. The planner turns
// a prediction into a trajectory (candidate_trajectory.h) and scores it (energy_score.h).
//
// Implementations: EnsemblePredictor (ensemble_predictor.h: the mean and every member) and
// GpSamplePaths (gp_sample_paths.h: the posterior mean and posterior sample functions).
#pragma once

#include <Eigen/Core>
#include <cassert>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ecotraj/learning/residual_network.h"
#include "ecotraj/ocp/task.h"

namespace ecotraj::learning {

/// What an evaluation must produce: y alone (dy and ddy may be left as they were; a predictor
/// may still write them) or y with its two xi-derivatives.
enum class PredictionParts { kValues, kValuesAndDerivatives };

/// A prediction at `capacity` points: y and its xi-derivatives dy, ddy (n x capacity each).
struct Prediction {
  Prediction(int n, int capacity) : y(Eigen::MatrixXd::Zero(n, capacity)), dy(y), ddy(y) {}
  Eigen::MatrixXd y, dy, ddy;
};

/// Per-thread buffers of a predictor (CandidatePredictor::MakeWorkspace): every candidate's
/// prediction at the points of the last evaluation, and what the predictor keeps per task.
class PredictorWorkspace {
 public:
  virtual ~PredictorWorkspace() = default;
  std::vector<Prediction> candidates;  ///< index = candidate (0 = the mean)
  /// Evaluate in full precision even where the predictor was made for less (an ensemble's
  /// PlannerOptions::float32): the trajectory views (candidate_trajectory.h) set it.
  bool full_precision = false;

  /// This workspace as the predictor's own workspace type W (what its MakeWorkspace made).
  template <typename W>
  W& As() noexcept {
    assert(dynamic_cast<W*>(this) != nullptr);
    return *static_cast<W*>(this);
  }
};

class CandidatePredictor {
 public:
  virtual ~CandidatePredictor() = default;

  int nv() const { return nv_; }
  TargetKind target() const { return target_; }
  /// Candidate 0 is the mean; the others are members or samples.
  int num_candidates() const { return num_candidates_; }
  /// "mean", "member 3", "sample 7".
  std::string CandidateName(int candidate) const {
    return candidate == 0 ? "mean" : others_ + " " + std::to_string(candidate);
  }

  /// Buffers for batches of up to `capacity` points (allocates; everything below does not).
  virtual std::unique_ptr<PredictorWorkspace> MakeWorkspace(int capacity) const = 0;
  /// The per-task constants (the task part of the inputs); q0, qf have nv() entries.
  virtual void SetTask(const ocp::Task& task, PredictorWorkspace* ws) const noexcept = 0;
  /// Every candidate at xi[0..count) into the prediction columns [first, first + count)
  /// (first + count <= capacity), after SetTask; the other columns are left as they are.
  void EvaluateAll(const double* xi, int count, PredictorWorkspace* ws, int first = 0,
                   PredictionParts parts = PredictionParts::kValuesAndDerivatives) const noexcept {
    Evaluate(kEveryCandidate, xi, count, ws, first, parts);
  }
  /// Candidate c at xi[0..count) into columns [first, first + count) of ws->candidates[c];
  /// other candidates' predictions may be overwritten there too.
  void EvaluateOne(int c, const double* xi, int count, PredictorWorkspace* ws, int first = 0,
                   PredictionParts parts = PredictionParts::kValuesAndDerivatives) const noexcept {
    Evaluate(c, xi, count, ws, first, parts);
  }
  /// The regressor's standard deviation (n x count, rad) at the points xi[0..count) of the last
  /// EvaluateAll (same xi and count, first = 0): across members, or the exact GP posterior one.
  virtual void StdDev(const double* xi, int count, PredictorWorkspace* ws,
                      Eigen::Ref<Eigen::MatrixXd> std_dev) const noexcept = 0;

 protected:
  /// `num_candidates` candidates of `nv` joints: the mean, then `others` 1, 2, ... ("member").
  CandidatePredictor(int nv, TargetKind target, int num_candidates, std::string others)
      : nv_(nv), target_(target), num_candidates_(num_candidates), others_(std::move(others)) {}

  static constexpr int kEveryCandidate = -1;
  /// Candidate `only` (every candidate for kEveryCandidate) at xi[0..count) into the
  /// prediction columns [first, first + count), after SetTask; `parts` as PredictionParts says.
  virtual void Evaluate(int only, const double* xi, int count, PredictorWorkspace* ws, int first,
                        PredictionParts parts) const noexcept = 0;

 private:
  int nv_;
  TargetKind target_;
  int num_candidates_;
  std::string others_;
};

}  // namespace ecotraj::learning
