#include "learning/svgp.h"

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ocp/prior.h"

namespace ecotraj::learning {
namespace {

constexpr double kJitter = 1e-8;

// Kmm's Cholesky with a jitter of kJitter times its largest diagonal entry (inducing points near
// xi = 0 or 1 have almost zero prior variance under the boundary kernel).
Eigen::MatrixXd Jittered(const Eigen::MatrixXd& kmm) {
  Eigen::MatrixXd k = kmm;
  k.diagonal().array() += kJitter * std::max(kmm.diagonal().maxCoeff(), 1e-300);
  return k;
}

Eigen::LLT<Eigen::MatrixXd> KmmCholesky(const Eigen::MatrixXd& kmm, double /*sf2*/) {
  return Eigen::LLT<Eigen::MatrixXd>(Jittered(kmm));
}

}  // namespace

BoundaryKernel::BoundaryKernel(const Normalizer& input, const GpHyperparameters& h)
    : input_(input),
      inv_l2_((-2.0 * h.log_lengthscales.array()).exp()),
      sf2_(std::exp(h.log_signal_variance)),
      boundary_(h.boundary_scaling) {}

double BoundaryKernel::operator()(const Eigen::Ref<const Eigen::RowVectorXd>& x1,
                                  const Eigen::Ref<const Eigen::RowVectorXd>& x2) const {
  const Eigen::ArrayXd d = (x1 - x2).transpose().array() / input_.scale.array();
  const double g = std::exp(-0.5 * (d.square() * inv_l2_).sum());
  if (!boundary_) return sf2_ * g;
  return ocp::BoundaryScaling(x1(0)).value * ocp::BoundaryScaling(x2(0)).value * sf2_ * g;
}

void BoundaryKernel::WithXiDerivatives(const Eigen::Ref<const Eigen::RowVectorXd>& x,
                                       const Eigen::Ref<const Eigen::RowVectorXd>& z, double* k,
                                       double* dk, double* ddk) const {
  const Eigen::ArrayXd d = (x - z).transpose().array() / input_.scale.array();
  const double g = std::exp(-0.5 * (d.square() * inv_l2_).sum());
  // d log g / d xi and its derivative (xi enters through x~_0 = (xi - shift) / scale).
  const double s0 = input_.scale(0);
  const double a = -d(0) * inv_l2_(0) / s0, da = -inv_l2_(0) / (s0 * s0);
  const double g1 = g * a, g2 = g * (a * a + da);
  const ocp::Derivatives2 sx =
      boundary_ ? ocp::BoundaryScaling(x(0)) : ocp::Derivatives2{1.0, 0.0, 0.0};
  const double c = sf2_ * (boundary_ ? ocp::BoundaryScaling(z(0)).value : 1.0);
  *k = c * sx.value * g;
  *dk = c * (sx.d1 * g + sx.value * g1);
  *ddk = c * (sx.d2 * g + 2.0 * sx.d1 * g1 + sx.value * g2);
}

Eigen::MatrixXd BoundaryKernel::Matrix(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) const {
  // Scaled inputs u = x / (scale l): the exponent is -1/2 |u_a - u_b|^2, expanded as
  // |u_a|^2 + |u_b|^2 - 2 u_a . u_b (one matrix product; clamped at 0 against rounding).
  const Eigen::RowVectorXd w =
      (input_.scale.array() * inv_l2_.rsqrt()).inverse().matrix().transpose();
  const Eigen::MatrixXd ua = a.array().rowwise() * w.array();
  const Eigen::MatrixXd ub = b.array().rowwise() * w.array();
  Eigen::MatrixXd d2 = -2.0 * ua * ub.transpose();
  d2.colwise() += ua.rowwise().squaredNorm();
  d2.rowwise() += ub.rowwise().squaredNorm().transpose();
  Eigen::MatrixXd k = sf2_ * (-0.5 * d2.array().max(0.0)).exp();
  if (boundary_) {
    Eigen::VectorXd sa(a.rows()), sb(b.rows());
    for (int i = 0; i < a.rows(); ++i) sa(i) = ocp::BoundaryScaling(a(i, 0)).value;
    for (int j = 0; j < b.rows(); ++j) sb(j) = ocp::BoundaryScaling(b(j, 0)).value;
    k.array().colwise() *= sa.array();
    k.array().rowwise() *= sb.transpose().array();
  }
  return k;
}

double CollapsedBound(const Normalizer& input, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                      const Eigen::MatrixXd& z, const GpHyperparameters& h) {
  const BoundaryKernel kernel(input, h);
  const double sn2 = std::exp(h.log_noise_variance), sn = std::sqrt(sn2);
  const int n = static_cast<int>(x.rows()), m = static_cast<int>(z.rows());
  const Eigen::LLT<Eigen::MatrixXd> l =
      KmmCholesky(kernel.Matrix(z, z), std::exp(h.log_signal_variance));
  if (l.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd a = l.matrixL().solve(kernel.Matrix(z, x)) / sn;  // M x N
  Eigen::MatrixXd b = Eigen::MatrixXd::Identity(m, m);
  b.noalias() += a * a.transpose();
  const Eigen::LLT<Eigen::MatrixXd> lb(b);
  if (lb.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
  const Eigen::VectorXd c = lb.matrixL().solve(a * y) / sn;
  double log_det = n * std::log(sn2);
  for (int i = 0; i < m; ++i) log_det += 2.0 * std::log(lb.matrixLLT()(i, i));
  const double quad = y.squaredNorm() / sn2 - c.squaredNorm();
  double trace = 0.0;
  for (int i = 0; i < n; ++i) trace += kernel(x.row(i), x.row(i));  // k(x, x) = sf^2 s(xi)^2
  trace -= sn2 * a.squaredNorm();
  return -0.5 * n * std::log(2.0 * M_PI) - 0.5 * log_det - 0.5 * quad - 0.5 * trace / sn2;
}

void Svgp::Fit(const Normalizer& input, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
               const Eigen::MatrixXd& z, const GpHyperparameters& h) {
  input_ = input;
  h_ = h;
  z_ = z;
  const BoundaryKernel kernel(input, h);
  const double sn = std::exp(0.5 * h.log_noise_variance);
  kmm_ = Jittered(kernel.Matrix(z, z));
  kmm_llt_.compute(kmm_);
  const Eigen::MatrixXd a = kmm_llt_.matrixL().solve(kernel.Matrix(z, x)) / sn;
  b_ = Eigen::MatrixXd::Identity(z.rows(), z.rows());
  b_.noalias() += a * a.transpose();
  sigma_llt_.compute(b_);
  // alpha = sn^-2 Sigma^-1 Kmn y with Sigma = L B L^T: alpha = L^-T B^-1 A y / sn.
  alpha_ = kmm_llt_.matrixU().solve(sigma_llt_.solve(a * y)) / sn;
  bound_ = CollapsedBound(input, x, y, z, h);
}

SvgpState Svgp::State() const { return {h_, z_, alpha_, kmm_, b_, bound_}; }

bool Svgp::SetState(const Normalizer& input, const SvgpState& state) {
  input_ = input;
  h_ = state.hyperparameters;
  z_ = state.inducing;
  alpha_ = state.alpha;
  kmm_ = state.kmm;
  b_ = state.b;
  bound_ = state.bound;
  kmm_llt_.compute(kmm_);
  sigma_llt_.compute(b_);
  return kmm_llt_.info() == Eigen::Success && sigma_llt_.info() == Eigen::Success;
}

Eigen::RowVectorXd Svgp::KernelRow(const Eigen::Ref<const Eigen::RowVectorXd>& x) const {
  const BoundaryKernel kernel(input_, h_);
  Eigen::RowVectorXd k(z_.rows());
  for (int j = 0; j < z_.rows(); ++j) k(j) = kernel(x, z_.row(j));
  return k;
}

double Svgp::mean(const Eigen::Ref<const Eigen::RowVectorXd>& x) const {
  return KernelRow(x).dot(alpha_);
}

double Svgp::variance(const Eigen::Ref<const Eigen::RowVectorXd>& x) const {
  const BoundaryKernel kernel(input_, h_);
  const Eigen::VectorXd w = kmm_llt_.matrixL().solve(KernelRow(x).transpose());
  const Eigen::VectorXd v = sigma_llt_.matrixL().solve(w);
  return std::max(0.0, kernel(x, x) - w.squaredNorm() + v.squaredNorm());
}

void Svgp::MeanWithXiDerivatives(const Eigen::Ref<const Eigen::RowVectorXd>& x, double* m,
                                 double* dm, double* ddm) const {
  const BoundaryKernel kernel(input_, h_);
  *m = *dm = *ddm = 0.0;
  for (int j = 0; j < z_.rows(); ++j) {
    double k, dk, ddk;
    kernel.WithXiDerivatives(x, z_.row(j), &k, &dk, &ddk);
    *m += k * alpha_(j);
    *dm += dk * alpha_(j);
    *ddm += ddk * alpha_(j);
  }
}

Eigen::MatrixXd Svgp::Covariance(const Eigen::MatrixXd& x) const {
  const BoundaryKernel kernel(input_, h_);
  const Eigen::MatrixXd w = kmm_llt_.matrixL().solve(kernel.Matrix(z_, x));
  const Eigen::MatrixXd v = sigma_llt_.matrixL().solve(w);
  return kernel.Matrix(x, x) - w.transpose() * w + v.transpose() * v;
}

Eigen::MatrixXd Svgp::Samples(const Eigen::MatrixXd& x, int count, unsigned seed) const {
  const Eigen::MatrixXd c = Covariance(x);
  Eigen::VectorXd mu(x.rows());
  for (int i = 0; i < x.rows(); ++i) mu(i) = mean(x.row(i));
  // C = P^T L D L^T P (pivoted LDL^T handles the zero-variance boundary rows exactly).
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(c);
  const Eigen::VectorXd d = ldlt.vectorD().cwiseMax(0.0).cwiseSqrt();
  const Eigen::MatrixXd l = ldlt.matrixL();
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd out(x.rows(), count);
  for (int s = 0; s < count; ++s) {
    Eigen::VectorXd e(x.rows());
    for (int i = 0; i < x.rows(); ++i) e(i) = normal(rng);
    const Eigen::VectorXd lde = l * d.cwiseProduct(e);
    out.col(s) = mu + (ldlt.transpositionsP().transpose() * lde);
  }
  // Zero prior variance (xi = 0, 1) means exactly the mean (which is 0 there).
  for (int i = 0; i < x.rows(); ++i) {
    if (c(i, i) == 0.0) out.row(i).setConstant(mu(i));
  }
  return out;
}

namespace {

class NegativeBound : public ceres::FirstOrderFunction {
 public:
  NegativeBound(const Normalizer& input, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                const Eigen::MatrixXd& z, bool boundary)
      : input_(input), x_(x), y_(y), z_(z), d_(static_cast<int>(x.cols())), boundary_(boundary) {}
  double Value(const double* p) const {
    GpHyperparameters h;
    h.log_lengthscales = Eigen::Map<const Eigen::VectorXd>(p, d_);
    h.log_signal_variance = p[d_];
    h.log_noise_variance = p[d_ + 1];
    h.boundary_scaling = boundary_;
    return -CollapsedBound(input_, x_, y_, z_, h) / x_.rows();
  }
  bool Evaluate(const double* p, double* cost, double* gradient) const override {
    *cost = Value(p);
    if (!std::isfinite(*cost)) return false;
    if (gradient) {
      std::vector<double> q(p, p + NumParameters());
      for (int i = 0; i < NumParameters(); ++i) {
        const double step = 1e-5;
        q[i] = p[i] + step;
        const double fp = Value(q.data());
        q[i] = p[i] - step;
        const double fm = Value(q.data());
        q[i] = p[i];
        gradient[i] = (fp - fm) / (2.0 * step);
      }
    }
    return true;
  }
  int NumParameters() const override { return d_ + 2; }

 private:
  const Normalizer& input_;
  const Eigen::MatrixXd& x_;
  const Eigen::VectorXd& y_;
  const Eigen::MatrixXd& z_;
  int d_;
  bool boundary_;
};

}  // namespace

GpFitReport FitGpHyperparameters(const Normalizer& input, const Eigen::MatrixXd& x,
                                 const Eigen::VectorXd& y, const Eigen::MatrixXd& z,
                                 GpHyperparameters* h, Svgp* gp, int max_iterations) {
  const auto start = std::chrono::steady_clock::now();
  const int d = static_cast<int>(x.cols());
  std::vector<double> p(d + 2);
  for (int i = 0; i < d; ++i) p[i] = h->log_lengthscales(i);
  p[d] = h->log_signal_variance;
  p[d + 1] = h->log_noise_variance;
  GpFitReport report;
  report.initial_bound = CollapsedBound(input, x, y, z, *h);
  ceres::GradientProblem problem(new NegativeBound(input, x, y, z, h->boundary_scaling));
  ceres::GradientProblemSolver::Options options;
  options.line_search_direction_type = ceres::LBFGS;
  options.max_num_iterations = max_iterations;
  options.logging_type = ceres::SILENT;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(options, problem, p.data(), &summary);
  h->log_lengthscales = Eigen::Map<const Eigen::VectorXd>(p.data(), d);
  h->log_signal_variance = p[d];
  h->log_noise_variance = p[d + 1];
  gp->Fit(input, x, y, z, *h);
  report.iterations = static_cast<int>(summary.iterations.size()) - 1;
  report.final_bound = gp->bound();
  report.message = summary.message;
  report.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ecotraj::learning
