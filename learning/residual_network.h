// A network regressor of the residual r(xi; q0, qf, tf) (or, for the ablation, of q itself).
//
// Inputs x = (xi, q0, qf, tf) are normalised, x~ = (x - shift) / scale (shift, scale fitted on the
// training data and stored with the model). With o(x~) the MLP output (mlp.h):
//   residual model:  r(xi) = s(xi) * (sigma o(x~)),   s(xi) = xi^2 (1 - xi)^2   (ocp/prior.h)
//   naive model:     q(xi) = mu + sigma o(x~)
// sigma (and mu) normalise the targets per joint. For the residual model r, r' vanish at xi = 0
// and 1 for any weights; the naive model has no such property (that is the ablation).
// Derivatives with respect to xi are exact (forward mode through the network, mlp.h); Predict
// is PredictAlongXi at one point.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ecotraj/learning/mlp.h"

namespace ecotraj::learning {

enum class TargetKind { kResidual, kNaive };

const char* TargetKindName(TargetKind kind);

/// Per-column affine normalisation x~ = (x - shift) / scale.
struct Normalizer {
  Eigen::VectorXd shift, scale;
  /// Fitted to the rows of `x` (mean and standard deviation; scale 1 for constant columns).
  /// With zero_shift the shift is 0 and the scale the root mean square.
  static Normalizer Fit(const Eigen::MatrixXd& x, bool zero_shift);
};

class ResidualNetwork {
 public:
  ResidualNetwork(TargetKind kind, int nv, const std::vector<int>& hidden);

  TargetKind kind() const { return kind_; }
  int nv() const { return nv_; }
  const Mlp& mlp() const { return mlp_; }

  Normalizer input;   ///< over (xi, q0, qf, tf)
  Normalizer output;  ///< over the targets (shift 0 for the residual model)
  Eigen::VectorXd parameters;

  /// The prediction (r or q) and its first two xi-derivatives at one input (allocates).
  void Predict(double xi, const Eigen::VectorXd& q0, const Eigen::VectorXd& qf, double tf,
               Eigen::Ref<Eigen::VectorXd> y, Eigen::Ref<Eigen::VectorXd> dy_dxi,
               Eigen::Ref<Eigen::VectorXd> ddy_dxi) const;

  /// The task's part of the first layer (Mlp::FirstLayerBase over the normalised q0, qf, tf):
  /// sizes()[1] entries into `base`; `x` (2n + 2 entries) receives the normalised inputs.
  void TaskBase(const Eigen::Ref<const Eigen::VectorXd>& q0,
                const Eigen::Ref<const Eigen::VectorXd>& qf, double tf,
                Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> base) const;

  /// The prediction and its first two xi-derivatives at xi[0..count) of the task of `base`
  /// (TaskBase), into the first count columns of y, dy_dxi, ddy_dxi (n x >= count); the
  /// output chain rule from the network's o, o', o'' (in xi):
  ///   residual: y = s sigma o,  y' = s' sigma o + s sigma o',
  ///             y'' = s'' sigma o + 2 s' sigma o' + s sigma o'';
  ///   naive:    y = mu + sigma o,  y' = sigma o',  y'' = sigma o''.
  /// count <= ws->capacity (mlp().MakeForwardModeWorkspace); allocates nothing. params_f: the
  /// parameters rounded to float for single-precision layers (Mlp::ForwardAlongInput); the
  /// chain rule above stays in double. derivatives = false: y alone (dy_dxi and ddy_dxi are
  /// not written; the double-precision layers then do a third of the work), the same y.
  void PredictAlongXi(const Eigen::Ref<const Eigen::VectorXd>& base, const double* xi, int count,
                      Mlp::ForwardModeWorkspace* ws, Eigen::Ref<Eigen::MatrixXd> y,
                      Eigen::Ref<Eigen::MatrixXd> dy_dxi, Eigen::Ref<Eigen::MatrixXd> ddy_dxi,
                      const float* params_f = nullptr, bool derivatives = true) const;

  /// Batched prediction for dataset inputs (N x (2n + 2)); N x n.
  Eigen::MatrixXd PredictBatch(const Eigen::MatrixXd& inputs) const;

 private:
  TargetKind kind_;
  int nv_;
  Mlp mlp_;
};

}  // namespace ecotraj::learning
