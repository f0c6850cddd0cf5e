#include "ecotraj/learning/svgp.h"

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "ecotraj/ocp/prior.h"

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

namespace {

// F and, when `gradient` is not null, its gradient (see CollapsedBoundGradient in the header).
double BoundAndGradient(const Normalizer& input, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                        const Eigen::MatrixXd& z, const GpHyperparameters& h,
                        Eigen::VectorXd* gradient) {
  const BoundaryKernel kernel(input, h);
  const double sn2 = std::exp(h.log_noise_variance), sn = std::sqrt(sn2), beta = 1.0 / sn2;
  const double sf2 = std::exp(h.log_signal_variance);
  const int n = static_cast<int>(x.rows()), m = static_cast<int>(z.rows());
  const int d = static_cast<int>(x.cols());
  const double kInf = std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd kmm = Jittered(kernel.Matrix(z, z));
  const Eigen::LLT<Eigen::MatrixXd> l(kmm);
  if (l.info() != Eigen::Success) return -kInf;
  const Eigen::MatrixXd kmn = kernel.Matrix(z, x);
  Eigen::MatrixXd a = kmn;  // A = L^-1 Kmn / sn (M x N)
  l.matrixL().solveInPlace(a);
  a /= sn;
  Eigen::MatrixXd b = Eigen::MatrixXd::Identity(m, m);
  b.selfadjointView<Eigen::Lower>().rankUpdate(a);
  b.triangularView<Eigen::StrictlyUpper>() = b.transpose();
  const Eigen::LLT<Eigen::MatrixXd> lb(b);
  if (lb.info() != Eigen::Success) return -kInf;
  const Eigen::VectorXd ay = a * y;
  const Eigen::VectorXd c = lb.matrixL().solve(ay) / sn;
  double log_det = n * std::log(sn2);
  for (int i = 0; i < m; ++i) log_det += 2.0 * std::log(lb.matrixLLT()(i, i));
  const double quad = y.squaredNorm() / sn2 - c.squaredNorm();
  // tr Knn: k(x, x) = sf^2 s(xi)^2 (sf^2 without the boundary scaling).
  double trace_knn = 0.0;
  for (int i = 0; i < n; ++i) {
    trace_knn += h.boundary_scaling ? sf2 * std::pow(ocp::BoundaryScaling(x(i, 0)).value, 2) : sf2;
  }
  const double trace = trace_knn - sn2 * a.squaredNorm();
  const double bound =
      -0.5 * n * std::log(2.0 * M_PI) - 0.5 * log_det - 0.5 * quad - 0.5 * trace / sn2;
  if (gradient == nullptr || !std::isfinite(bound)) return bound;

  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(m, m);
  const Eigen::MatrixXd b_inv = lb.solve(identity);
  const Eigen::VectorXd bay = lb.solve(ay);           // B^-1 A y
  const Eigen::VectorXd r = y - a.transpose() * bay;  // y - beta Knm v
  const Eigen::VectorXd w = l.matrixU().solve(bay);   // L^-T B^-1 A y = v / sn
  // dF/dKmn = (dF/dKnm)^T = sn^-1 L^-T (I - B^-1) A + beta^2 sn w r^T (M x N).
  Eigen::MatrixXd g_mn = l.matrixU().solve(identity - b_inv) * a / sn;
  g_mn.noalias() += (beta * beta * sn) * w * r.transpose();
  // dF/dKmm = L^-T S L^-1 - beta^2 v v^T / 2 with S = I - B^-1 / 2 - B / 2 (symmetric).
  const Eigen::MatrixXd ls = l.matrixU().solve(identity - 0.5 * b_inv - 0.5 * b);  // L^-T S
  Eigen::MatrixXd g_mm = l.matrixU().solve(ls.transpose()).transpose();
  g_mm.noalias() -= (0.5 * beta * beta * sn2) * w * w.transpose();
  // W = dF/dK o K for both kernel matrices. Kmm carries its jitter: only its diagonal differs,
  // where the distances below vanish, and the jitter is proportional to sf^2.
  const Eigen::MatrixXd w_mn = g_mn.cwiseProduct(kmn);
  const Eigen::MatrixXd w_mm = g_mm.cwiseProduct(kmm);
  // Scaled inputs u = (x - shift) / (scale l), so dk/dlog l_j = k (u1_j - u2_j)^2 and
  //     sum_ab W_ab (u_aj - u_bj)^2 = sum_a (W 1)_a u_aj^2 + sum_b (W^T 1)_b u_bj^2
  //                                   - 2 sum_a u_aj (W U_b)_aj.
  const Eigen::RowVectorXd inv_length =
      (input.scale.array() * h.log_lengthscales.array().exp()).inverse().matrix().transpose();
  const Eigen::MatrixXd ux =
      (x.rowwise() - input.shift.transpose()).array().rowwise() * inv_length.array();
  const Eigen::MatrixXd uz =
      (z.rowwise() - input.shift.transpose()).array().rowwise() * inv_length.array();
  auto distance_term = [](const Eigen::MatrixXd& wab, const Eigen::MatrixXd& ua,
                          const Eigen::MatrixXd& ub) -> Eigen::VectorXd {
    const Eigen::VectorXd row_sum = wab.rowwise().sum(), col_sum = wab.colwise().sum();
    const Eigen::MatrixXd wub = wab * ub;
    return ua.array().square().matrix().transpose() * row_sum +
           ub.array().square().matrix().transpose() * col_sum -
           2.0 * ua.cwiseProduct(wub).colwise().sum().transpose();
  };
  gradient->resize(d + 2);
  gradient->head(d) = distance_term(w_mn, uz, ux) + distance_term(w_mm, uz, uz);
  (*gradient)(d) = w_mn.sum() + w_mm.sum() - 0.5 * beta * trace_knn;  // dk/dlog sf^2 = k
  (*gradient)(d + 1) =
      -0.5 * (n - 2.0 * m + b.trace() + b_inv.trace()) + 0.5 * beta * (r.squaredNorm() + trace_knn);
  return bound;
}

}  // namespace

double CollapsedBound(const Normalizer& input, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                      const Eigen::MatrixXd& z, const GpHyperparameters& h) {
  return BoundAndGradient(input, x, y, z, h, nullptr);
}

double CollapsedBoundGradient(const Normalizer& input, const Eigen::MatrixXd& x,
                              const Eigen::VectorXd& y, const Eigen::MatrixXd& z,
                              const GpHyperparameters& h, Eigen::VectorXd* gradient) {
  return BoundAndGradient(input, x, y, z, h, gradient);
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

Eigen::VectorXd Svgp::Means(const Eigen::MatrixXd& x) const {
  return BoundaryKernel(input_, h_).Matrix(x, z_) * alpha_;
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

// -F / N over (log l, log sf^2, log sn^2) for Ceres, with the analytic gradient.
class NegativeBound : public ceres::FirstOrderFunction {
 public:
  NegativeBound(const Normalizer& input, const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                const Eigen::MatrixXd& z, bool boundary)
      : input_(input), x_(x), y_(y), z_(z), d_(static_cast<int>(x.cols())), boundary_(boundary) {}
  bool Evaluate(const double* p, double* cost, double* gradient) const override {
    const GpHyperparameters h = Unpack(p, d_, boundary_);
    Eigen::VectorXd g;
    const double f = BoundAndGradient(input_, x_, y_, z_, h, gradient ? &g : nullptr);
    if (!std::isfinite(f)) return false;
    *cost = -f / x_.rows();
    if (gradient) {
      if (!g.allFinite()) return false;
      Eigen::Map<Eigen::VectorXd>(gradient, d_ + 2) = -g / x_.rows();
    }
    return true;
  }
  int NumParameters() const override { return d_ + 2; }

  static GpHyperparameters Unpack(const double* p, int d, bool boundary) {
    GpHyperparameters h;
    h.log_lengthscales = Eigen::Map<const Eigen::VectorXd>(p, d);
    h.log_signal_variance = p[d];
    h.log_noise_variance = p[d + 1];
    h.boundary_scaling = boundary;
    return h;
  }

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
                                 const GpFitOptions& options, GpHyperparameters* h, Svgp* gp) {
  const auto start = std::chrono::steady_clock::now();
  const int d = static_cast<int>(x.cols()), n = static_cast<int>(x.rows());
  GpFitReport report;
  report.initial_bound = CollapsedBound(input, x, y, z, *h);
  // The rows the hyperparameters are fitted on: all, or a seeded random subset.
  Eigen::MatrixXd x_fit;
  Eigen::VectorXd y_fit;
  const bool subset = options.hyperparameter_rows > 0 && options.hyperparameter_rows < n;
  if (subset) {
    std::vector<int> rows(n);
    std::iota(rows.begin(), rows.end(), 0);
    std::mt19937 rng(options.seed);
    std::shuffle(rows.begin(), rows.end(), rng);
    rows.resize(options.hyperparameter_rows);
    std::sort(rows.begin(), rows.end());
    x_fit = x(rows, Eigen::all);
    y_fit = y(rows);
  }
  const Eigen::MatrixXd& xf = subset ? x_fit : x;
  const Eigen::VectorXd& yf = subset ? y_fit : y;
  report.fit_rows = static_cast<int>(xf.rows());
  std::vector<double> p(d + 2);
  Eigen::Map<Eigen::VectorXd>(p.data(), d) = h->log_lengthscales;
  p[d] = h->log_signal_variance;
  p[d + 1] = h->log_noise_variance;
  if (options.max_iterations > 0) {
    ceres::GradientProblem problem(new NegativeBound(input, xf, yf, z, h->boundary_scaling));
    ceres::GradientProblemSolver::Options solver;
    solver.line_search_direction_type = ceres::LBFGS;
    solver.max_num_iterations = options.max_iterations;
    solver.logging_type = ceres::SILENT;
    ceres::GradientProblemSolver::Summary summary;
    ceres::Solve(solver, problem, p.data(), &summary);
    report.iterations = static_cast<int>(summary.iterations.size()) - 1;
    report.message = summary.message;
  } else {
    report.message = "no iterations requested";
  }
  *h = NegativeBound::Unpack(p.data(), d, h->boundary_scaling);
  gp->Fit(input, x, y, z, *h);
  report.final_bound = gp->bound();
  report.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

GpFitReport FitGpHyperparameters(const Normalizer& input, const Eigen::MatrixXd& x,
                                 const Eigen::VectorXd& y, const Eigen::MatrixXd& z,
                                 GpHyperparameters* h, Svgp* gp, int max_iterations) {
  GpFitOptions options;
  options.max_iterations = max_iterations;
  return FitGpHyperparameters(input, x, y, z, options, h, gp);
}

}  // namespace ecotraj::learning
