// The NN ensemble as planner candidates (the paper's): candidate 0 is the ensemble mean, candidate
// k = 1..M member k. Every member is evaluated by ResidualNetwork::PredictAlongXi (batched forward
// mode through the network, mlp.h), the task's part of the first layer once per task. The mean
// is (1/M) sum_k of the members' predictions and derivatives; the standard deviation across the
// members is sqrt(sum_k (y_k - mean)^2 / (M - 1)) (0 for one member).
#pragma once

#include <vector>

#include "ecotraj/learning/nn_ensemble.h"
#include "ecotraj/learning/planner/candidate_predictor.h"

namespace ecotraj::learning {

class EnsemblePredictor final : public CandidatePredictor {
 public:
  /// Copies the members (and with float32 their parameters rounded to float: the hidden and
  /// output layers then run in single precision, Mlp::ForwardAlongInput). Throws
  /// InvalidArgument for an ensemble without members or with members of different sizes or
  /// kinds.
  explicit EnsemblePredictor(const NnEnsemble& ensemble, bool float32 = false);
  bool float32() const { return !params_f_.empty(); }

  std::unique_ptr<PredictorWorkspace> MakeWorkspace(int capacity) const override;
  void SetTask(const ocp::Task& task, PredictorWorkspace* ws) const noexcept override;
  void StdDev(const double* xi, int count, PredictorWorkspace* ws,
              Eigen::Ref<Eigen::MatrixXd> std_dev) const noexcept override;

 private:
  void Evaluate(int only, const double* xi, int count, PredictorWorkspace* ws, int first,
                PredictionParts parts) const noexcept override;
  void EvaluateMember(int k, const double* xi, int count, PredictorWorkspace* ws, int first,
                      PredictionParts parts) const noexcept;

  std::vector<ResidualNetwork> members_;
  std::vector<Eigen::VectorXf> params_f_;  // per member with float32, else empty
};

}  // namespace ecotraj::learning
