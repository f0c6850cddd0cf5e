#include "ecotraj/learning/planner/plan_limits.h"

#include <algorithm>
#include <memory>
#include <vector>

#include "ecotraj/learning/planner/candidate_trajectory.h"

namespace ecotraj::learning {
namespace {

// The returned trajectory tabulated at the times ocp::CheckLimits samples (the same expression
// on the same breakpoints), evaluated in batches of the planner's capacity: one pass of the
// regressor per batch instead of one per time. Evaluate looks a time up in the table and falls
// back to evaluating the regressor at that one time, so the check reads exactly the values the
// untabulated trajectory gives (the batched evaluation of a point does not depend on the batch).
class TabulatedTrajectory final : public ocp::Trajectory {
 public:
  static constexpr size_t kMaxTabulated = size_t{1} << 20;

  TabulatedTrajectory(const Planner& planner, PlannerWorkspace* ws, int candidate,
                      const ocp::LimitCheckOptions& options)
      : view_(CandidateTrajectory(planner, ws, candidate)) {
    breaks_ = view_->Breakpoints();
    const int pieces = std::max(1, static_cast<int>(breaks_.size()) - 1);
    const int per_piece =
        std::max(options.samples_per_piece, (options.min_samples - 1 + pieces - 1) / pieces + 1);
    for (int p = 0; p < pieces; ++p) {
      const double t0 = breaks_.size() >= 2 ? breaks_[p] : 0.0;
      const double t1 = breaks_.size() >= 2 ? breaks_[p + 1] : view_->tf();
      for (int k = 0; k < per_piece; ++k) {
        if (p > 0 && k == 0) continue;
        if (times_.size() > kMaxTabulated) break;
        times_.push_back(t0 + (t1 - t0) * k / (per_piece - 1));
      }
    }
    // (A table past kMaxTabulated times would be larger than the check is useful: evaluate
    // those one at a time.)
    if (times_.size() > kMaxTabulated) {
      times_.clear();
      return;
    }
    const int n = planner.model().nv(), count = static_cast<int>(times_.size());
    q_.resize(n, count);
    v_.resize(n, count);
    a_.resize(n, count);
    const int batch = std::max(1, planner.capacity());
    for (int begin = 0; begin < count; begin += batch) {
      const int size = std::min(batch, count - begin);
      EvaluateCandidate(planner, ws, candidate, times_.data() + begin, size,
                        q_.middleCols(begin, size), v_.middleCols(begin, size),
                        a_.middleCols(begin, size));
    }
    sorted_ = std::is_sorted(times_.begin(), times_.end());
  }

  int nv() const override { return view_->nv(); }
  double tf() const override { return view_->tf(); }
  std::vector<double> Breakpoints() const override { return breaks_; }
  void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                Eigen::Ref<Eigen::VectorXd> a) const override {
    if (sorted_) {
      const auto it = std::lower_bound(times_.begin(), times_.end(), t);
      if (it != times_.end() && *it == t) {
        const Eigen::Index k = it - times_.begin();
        q = q_.col(k);
        v = v_.col(k);
        a = a_.col(k);
        return;
      }
    }
    view_->Evaluate(t, q, v, a);
  }

 private:
  std::unique_ptr<ocp::Trajectory> view_;
  std::vector<double> breaks_, times_;
  Eigen::MatrixXd q_, v_, a_;
  bool sorted_ = false;
};

}  // namespace

PlanStatus CheckPlanLimits(const Planner& planner, PlannerWorkspace* ws,
                           const ocp::LimitCheckOptions& options) {
  if (ws == nullptr) return PlanStatus::kWrongWorkspace;
  if (ws->owner != &planner.predictor() || ws->result.status != PlanStatus::kOk) {
    return ws->owner != &planner.predictor() ? PlanStatus::kWrongWorkspace : ws->result.status;
  }
  const TabulatedTrajectory returned(planner, ws, ws->result.returned, options);
  ws->result.limits = ocp::CheckLimits(planner.model(), returned, options);
  if (!ws->result.limits.feasible) ws->result.status = PlanStatus::kLimitsViolated;
  return ws->result.status;
}

}  // namespace ecotraj::learning
