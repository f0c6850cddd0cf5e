// The GP regressor as planner candidates: candidate 0 is the posterior mean, candidates
// 1..samples are posterior sample *functions* of the input, drawn once from a seed when the
// predictor is built, by pathwise conditioning of a prior sample (Wilson et al. 2020), per joint:
//
//     f_s(x) = g_s(x) + k(x, Z) Kmm^-1 (u_s - g_s(Z)),   u_s ~ q(u) = N(m_u, S_u),
//
// Z the inducing inputs, g_s(x) = s(xi) h_s(x) a prior draw with h_s from F random Fourier
// features of the RBF part (in the scaled inputs u = x / (scale l)):
//
//     h_s(x) = sf sqrt(2 / F) sum_f cos(omega_f . u(x) + b_f),  omega_f ~ N(0, I), b_f ~ U(0, 2
//     pi).
//
// With Kmm = L L^T and B = C C^T (svgp.h), Kmm^-1 u_s = alpha + W eps, W = L^-T C^-T, eps ~ N(0,
// I). Samples are smooth with exact xi-derivatives and vanish with their first derivative at xi = 0
// and 1 (every term carries s(xi)); their spread approaches the full posterior variance as F
// grows (far from the data it is the prior's). With F = 0 the samples are the inducing part only,
// k(x, Z) Kmm^-1 u_s, whose spread k_xm Sigma^-1 k_mx vanishes far from the inducing points. The
// reported standard deviation is always the exact posterior one,
// sqrt(k_xx - k_xm (Kmm^-1 - Sigma^-1) k_mx), times the output scale.
//
// The kernel rows k(x_g, Z) and their xi-derivatives are evaluated here in batches in the scaled
// form (task part of the distances once per task); BoundaryKernel::WithXiDerivatives (svgp.h) is
// the same kernel one pair at a time.
#pragma once

#include <vector>

#include "ecotraj/learning/gp_regressor.h"
#include "ecotraj/learning/planner/candidate_predictor.h"

namespace ecotraj::learning {

class GpSamplePaths final : public CandidatePredictor {
 public:
  /// `samples` sample functions with `prior_features` (F) features each, drawn from `seed`.
  /// Throws InvalidArgument for a GP without joints or negative counts.
  GpSamplePaths(const GpRegressor& gp, int samples, int prior_features, unsigned seed);

  std::unique_ptr<PredictorWorkspace> MakeWorkspace(int capacity) const override;
  void SetTask(const ocp::Task& task, PredictorWorkspace* ws) const noexcept override;
  void StdDev(const double* xi, int count, PredictorWorkspace* ws,
              Eigen::Ref<Eigen::MatrixXd> std_dev) const noexcept override;

 private:
  struct Joint {
    bool boundary = true;
    double sf2 = 1.0;
    Eigen::ArrayXd w;               // 1 / (input scale * lengthscale), per input column
    Eigen::MatrixXd u;              // M x d: scaled inducing inputs
    Eigen::VectorXd cz;             // sf2 s(xi_z)
    Eigen::MatrixXd aug;            // M x (S + 1): alpha, alpha + W eps_s - Kmm^-1 g_s(Z)
    Eigen::MatrixXd p;              // Kmm^-1 - Sigma^-1
    Eigen::MatrixXd omega;          // (S F) x d: prior-sample frequencies (scaled inputs)
    Eigen::VectorXd phase;          // S F
    Eigen::VectorXd om_xi, om_xi2;  // S F: d theta / d xi = omega(:, 0) w(0), and its square
    double amplitude = 0.0;         // sf sqrt(2 / F)
  };

  void Evaluate(int only, const double* xi, int count, PredictorWorkspace* ws, int first,
                PredictionParts parts) const noexcept override;

  int samples_, features_;
  Normalizer output_;
  std::vector<Joint> joints_;
};

}  // namespace ecotraj::learning
