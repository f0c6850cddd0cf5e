// Sparse variational GP regression of one output with the boundary kernel of the paper:
//     k(x1, x2) = s(xi1) s(xi2) sf^2 exp(-1/2 sum_j ((x~1_j - x~2_j) / l_j)^2),
// x~ the normalised inputs (xi, q0, qf, tf), s(xi) = xi^2 (1 - xi)^2 on the raw xi, ARD
// lengthscales l_j. Since k(x, .) = 0 and dk(x, .)/dxi = 0 at xi = 0 and 1, the posterior mean,
// variance and samples, and the mean's xi-derivative, vanish there for any data (the paper's
// appendix).
//
// Inference: Titsias' collapsed bound with M inducing inputs Z and a Gaussian likelihood of
// variance sn^2; the optimal q(u) is used in closed form (no variational parameters to fit):
//     Sigma = Kmm + sn^-2 Kmn Knm,   mean(x) = sn^-2 k_xm Sigma^-1 Kmn y,
//     var(x) = k_xx - k_xm Kmm^-1 k_mx + k_xm Sigma^-1 k_mx.
// With Z equal to the training inputs this is the exact GP posterior. The hyperparameters
// (log l_j, log sf^2, log sn^2) maximise the collapsed bound
//     F = log N(y | 0, Qnn + sn^2 I) - tr(Knn - Qnn) / (2 sn^2),   Qnn = Knm Kmm^-1 Kmn,
// with Ceres (GradientProblemSolver, L-BFGS) and its analytic gradient (CollapsedBoundGradient);
// Z stays fixed (the callers draw it as a seeded random subset of the training rows). The
// hyperparameters may be fitted on a seeded subset of the rows (GpFitOptions::hyperparameter_rows);
// q(u) is then computed on all rows.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <string>

#include "ecotraj/learning/residual_network.h"

namespace ecotraj::learning {

struct GpHyperparameters {
  Eigen::VectorXd log_lengthscales;  ///< d, in normalised input units
  double log_signal_variance = 0.0;
  double log_noise_variance = std::log(1e-4);
  /// Not fitted: false drops s(xi1) s(xi2) (the plain RBF kernel of the naive ablation model).
  bool boundary_scaling = true;
};

class BoundaryKernel {
 public:
  BoundaryKernel(const Normalizer& input, const GpHyperparameters& h);
  /// k(x1, x2) for raw inputs (rows of the dataset's input matrix).
  double operator()(const Eigen::Ref<const Eigen::RowVectorXd>& x1,
                    const Eigen::Ref<const Eigen::RowVectorXd>& x2) const;
  /// k(x, z) and its first two derivatives with respect to x's xi.
  void WithXiDerivatives(const Eigen::Ref<const Eigen::RowVectorXd>& x,
                         const Eigen::Ref<const Eigen::RowVectorXd>& z, double* k, double* dk,
                         double* ddk) const;
  /// Matrix K(A, B) for raw inputs (rows).
  Eigen::MatrixXd Matrix(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) const;

 private:
  Normalizer input_;
  Eigen::ArrayXd inv_l2_;  // 1 / l_j^2
  double sf2_;
  bool boundary_;
};

/// Everything a fitted Svgp needs to predict (for model files).
struct SvgpState {
  GpHyperparameters hyperparameters;
  Eigen::MatrixXd inducing;  ///< M x d raw inputs
  Eigen::VectorXd alpha;     ///< sn^-2 Sigma^-1 Kmn y
  Eigen::MatrixXd kmm;       ///< Kmm with its jitter
  Eigen::MatrixXd b;         ///< I + sn^-2 L^-1 Kmn Knm L^-T, Kmm = L L^T
  double bound = 0.0;
};

class Svgp {
 public:
  SvgpState State() const;
  /// Restores a fitted GP; false when the stored matrices are not positive definite.
  bool SetState(const Normalizer& input, const SvgpState& state);

  /// Fits q(u) for the given hyperparameters. x: N x d raw inputs, y: N targets, z: M x d.
  void Fit(const Normalizer& input, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
           const Eigen::MatrixXd& z, const GpHyperparameters& h);

  double mean(const Eigen::Ref<const Eigen::RowVectorXd>& x) const;
  double variance(const Eigen::Ref<const Eigen::RowVectorXd>& x) const;
  /// The mean and its first two xi-derivatives (exact, through derivative kernels).
  void MeanWithXiDerivatives(const Eigen::Ref<const Eigen::RowVectorXd>& x, double* m, double* dm,
                             double* ddm) const;
  /// Posterior means at the rows of x (N x d raw inputs), batched; N entries.
  Eigen::VectorXd Means(const Eigen::MatrixXd& x) const;
  /// Joint posterior covariance over the rows of x.
  Eigen::MatrixXd Covariance(const Eigen::MatrixXd& x) const;
  /// `count` posterior samples over the rows of x (columns of the result), seeded. Points of zero
  /// variance (xi = 0, 1) get exactly the mean.
  Eigen::MatrixXd Samples(const Eigen::MatrixXd& x, int count, unsigned seed) const;

  /// The collapsed bound F at the fitted hyperparameters.
  double bound() const { return bound_; }
  const GpHyperparameters& hyperparameters() const { return h_; }
  const Eigen::MatrixXd& inducing() const { return z_; }

 private:
  Eigen::RowVectorXd KernelRow(const Eigen::Ref<const Eigen::RowVectorXd>& x) const;

  Normalizer input_;
  GpHyperparameters h_;
  Eigen::MatrixXd z_;
  Eigen::VectorXd alpha_;    // sn^-2 Sigma^-1 Kmn y
  Eigen::MatrixXd kmm_, b_;  // jittered Kmm and B = I + A A^T (model files)
  Eigen::LLT<Eigen::MatrixXd> kmm_llt_, sigma_llt_;
  double bound_ = 0.0;
};

/// Collapsed bound F for hyperparameters (used by the fit and its tests); -inf when Kmm or
/// I + sn^-2 L^-1 Kmn Knm L^-T is not numerically positive definite.
double CollapsedBound(const Normalizer& input, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                      const Eigen::MatrixXd& z, const GpHyperparameters& h);

/// F and its exact gradient with respect to the fitted hyperparameters, in the order
///     (log l_1, ..., log l_d, log sf^2, log sn^2)   (d + 2 entries, resized),
/// the jitter of Kmm (1e-8 times its largest diagonal entry, proportional to sf^2) included.
/// With Kmm = L L^T, A = sn^-1 L^-1 Kmn, B = I + A A^T, beta = sn^-2 and r = y - A^T B^-1 A y:
///     dF/dKnm = sn^-1 A^T (I - B^-1) L^-1 + beta^2 r v^T,   v = Sigma^-1 Kmn y,
///     dF/dKmm = L^-T (I - B^-1 / 2 - B / 2) L^-1 - beta^2 v v^T / 2,
///     dF/d diag Knn = -beta / 2,
///     dF/dlog sn^2 = -(N - 2M + tr B + tr B^-1) / 2 + beta (|r|^2 + tr Knn) / 2,
/// chained through dk/dlog l_j = k (x~1_j - x~2_j)^2 / l_j^2 and dk/dlog sf^2 = k.
/// O(N M^2 + N M d) time, O(N M) memory. Returns -inf (gradient unspecified) where
/// CollapsedBound does.
double CollapsedBoundGradient(const Normalizer& input, const Eigen::MatrixXd& x,
                              const Eigen::VectorXd& y, const Eigen::MatrixXd& z,
                              const GpHyperparameters& h, Eigen::VectorXd* gradient);

struct GpFitOptions {
  int max_iterations = 100;  ///< L-BFGS iterations
  /// Rows the hyperparameters are fitted on: 0 or >= N means all rows, otherwise a seeded random
  /// subset of this many rows (samples along a trajectory are densely correlated, so a few
  /// thousand rows spread over all trajectories determine the hyperparameters). q(u) and the
  /// reported bounds always use all rows.
  int hyperparameter_rows = 0;
  unsigned seed = 1;  ///< draws the subset
};

struct GpFitReport {
  int iterations = 0;
  int fit_rows = 0;  ///< rows the hyperparameters were fitted on
  /// F on all rows at the initial and the fitted hyperparameters.
  double initial_bound = 0.0, final_bound = 0.0, time_s = 0.0;
  std::string message;  ///< Ceres' termination message
};

/// Maximises the collapsed bound over the hyperparameters with Ceres (L-BFGS, analytic gradient
/// of -F / N), starting from `h`, then fits q(u) on all rows. Z fixed. On return `h` holds the
/// fitted hyperparameters (the best point Ceres reached).
GpFitReport FitGpHyperparameters(const Normalizer& input, const Eigen::MatrixXd& x,
                                 const Eigen::VectorXd& y, const Eigen::MatrixXd& z,
                                 const GpFitOptions& options, GpHyperparameters* h, Svgp* gp);
/// The same on all rows with `max_iterations` L-BFGS iterations.
GpFitReport FitGpHyperparameters(const Normalizer& input, const Eigen::MatrixXd& x,
                                 const Eigen::VectorXd& y, const Eigen::MatrixXd& z,
                                 GpHyperparameters* h, Svgp* gp, int max_iterations = 100);

}  // namespace ecotraj::learning
