#include "ecotraj/learning/planner.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/rnea_derivatives.h"
#include "ecotraj/learning/matmul.h"
#include "ecotraj/learning/model_file.h"
#include "ecotraj/learning/quintic_hermite.h"
#include "ecotraj/ocp/energy.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {

// Evaluates every candidate of a regressor at a batch of xi values of one task: the prediction
// (residual or q) and its first two xi-derivatives, into per-candidate n x capacity slots.
class CandidatePredictor {
 public:
  virtual ~CandidatePredictor() = default;
  virtual int num_candidates() const = 0;
  virtual std::string CandidateName(int c) const = 0;
  /// Per-task constants (the task part of the inputs). q0, qf of the model's size.
  virtual void SetTask(const ocp::Task& task) = 0;
  /// All candidates at xi[0..count).
  virtual void EvaluateAll(const double* xi, int count) = 0;
  /// Candidate c at xi[0..count) into slot c (other slots may be overwritten). Slot
  /// num_candidates() is the planner's (the polished combination).
  virtual void EvaluateOne(int c, const double* xi, int count) = 0;
  /// Standard deviation (n x count) at the points of the last EvaluateAll.
  virtual void StdDev(int count, Eigen::Ref<Eigen::MatrixXd> std_dev) = 0;

  std::vector<Eigen::MatrixXd> y, dy, ddy;  // per candidate: n x capacity

 protected:
  void Allocate(int candidates, int n, int capacity) {
    y.assign(candidates, Eigen::MatrixXd::Zero(n, capacity));
    dy = y;
    ddy = y;
  }
};

namespace {

class EnsemblePredictor final : public CandidatePredictor {
 public:
  EnsemblePredictor(const NnEnsemble& e, int capacity)
      : kind_(e.members.front().kind()), n_(e.nv()), capacity_(capacity) {
    for (const ResidualNetwork& net : e.members) {
      Member m;
      m.sizes = net.mlp().sizes();
      m.params = net.parameters;
      m.input = net.input;
      m.output = net.output;
      m.c1.resize(m.sizes[1]);
      members_.push_back(std::move(m));
    }
    const std::vector<int>& sizes = members_.front().sizes;
    for (size_t l = 1; l < sizes.size(); ++l) {
      act_.push_back(Eigen::MatrixXd::Zero(sizes[l], 3 * capacity));
    }
    Allocate(num_candidates() + 1, n_, capacity);  // + the polished slot
  }

  int num_candidates() const override { return static_cast<int>(members_.size()) + 1; }
  std::string CandidateName(int c) const override {
    return c == 0 ? "mean" : "member " + std::to_string(c);
  }

  void SetTask(const ocp::Task& task) override {
    for (Member& m : members_) {
      // c1 = W1[:, 1:] x~_rest + b1, the task part of the first layer.
      const int h1 = m.sizes[1], d = m.sizes[0];
      const Eigen::Map<const Eigen::MatrixXd> w1(m.params.data(), h1, d);
      m.c1 = Eigen::Map<const Eigen::VectorXd>(m.params.data() + h1 * d, h1);
      for (int j = 1; j < d; ++j) {
        const double raw = j <= n_ ? task.q0(j - 1) : j <= 2 * n_ ? task.qf(j - 1 - n_) : task.tf;
        m.c1 += w1.col(j) * ((raw - m.input.shift(j)) / m.input.scale(j));
      }
    }
  }

  void EvaluateAll(const double* xi, int count) override {
    for (int k = 0; k < static_cast<int>(members_.size()); ++k) EvaluateMember(k, xi, count);
    const double inv = 1.0 / static_cast<double>(members_.size());
    y[0].leftCols(count).setZero();
    dy[0].leftCols(count).setZero();
    ddy[0].leftCols(count).setZero();
    for (int k = 1; k <= static_cast<int>(members_.size()); ++k) {
      y[0].leftCols(count) += inv * y[k].leftCols(count);
      dy[0].leftCols(count) += inv * dy[k].leftCols(count);
      ddy[0].leftCols(count) += inv * ddy[k].leftCols(count);
    }
  }

  void EvaluateOne(int c, const double* xi, int count) override {
    if (c == 0) {
      EvaluateAll(xi, count);
    } else {
      EvaluateMember(c - 1, xi, count);
    }
  }

  void StdDev(int count, Eigen::Ref<Eigen::MatrixXd> std_dev) override {
    const int m = static_cast<int>(members_.size());
    std_dev.leftCols(count).setZero();
    if (m < 2) return;
    for (int k = 1; k <= m; ++k) {
      std_dev.leftCols(count) +=
          (y[k].leftCols(count) - y[0].leftCols(count)).array().square().matrix();
    }
    std_dev.leftCols(count) = (std_dev.leftCols(count) / (m - 1.0)).array().sqrt().matrix();
  }

 private:
  struct Member {
    std::vector<int> sizes;
    Eigen::VectorXd params;
    Normalizer input, output;
    Eigen::VectorXd c1;
  };

  // Forward mode in xi through the network, all points at once: each layer's activations are
  // [h, dh/dxi, d2h/dxi2] side by side (3 count columns), so every layer is one matrix product.
  void EvaluateMember(int k, const double* xi, int count) {
    const Member& m = members_[k];
    const int layers = static_cast<int>(m.sizes.size()) - 1;
    const int d = m.sizes[0];
    int offset = 0;
    // Layer 1: z = c1 + w_xi xi~, dz/dxi = w_xi / scale_0 (constant), d2z/dxi2 = 0.
    {
      const int h1 = m.sizes[1];
      const Eigen::Map<const Eigen::MatrixXd> w1(m.params.data(), h1, d);
      const double k0 = 1.0 / m.input.scale(0);
      Eigen::MatrixXd& a = act_[0];
      for (int g = 0; g < count; ++g) {
        a.col(g) = m.c1 + w1.col(0) * ((xi[g] - m.input.shift(0)) * k0);
      }
      offset += h1 * d + h1;
      for (int g = 0; g < count; ++g) {
        a.col(count + g) = w1.col(0) * k0;
        a.col(2 * count + g).setZero();
      }
      if (layers > 1) {
        const long size = static_cast<long>(h1) * count;
        TanhLayer(a.data(), a.data() + size, a.data() + 2 * size, size);
      }
    }
    for (int l = 2; l <= layers; ++l) {
      const int rows = m.sizes[l], cols = m.sizes[l - 1];
      const Eigen::Map<const Eigen::MatrixXd> w(m.params.data() + offset, rows, cols);
      const Eigen::Map<const Eigen::VectorXd> b(m.params.data() + offset + rows * cols, rows);
      offset += rows * cols + rows;
      Eigen::MatrixXd& out = act_[l - 1];
      MatMul(w.data(), rows, act_[l - 2].data(), cols, out.data(), rows, rows, cols, 3 * count);
      out.leftCols(count).colwise() += b;
      if (l == layers) break;
      const long size = static_cast<long>(rows) * count;
      TanhLayer(out.data(), out.data() + size, out.data() + 2 * size, size);
    }
    const Eigen::MatrixXd& o = act_[layers - 1];
    Eigen::MatrixXd& yk = y[k + 1];
    Eigen::MatrixXd& dyk = dy[k + 1];
    Eigen::MatrixXd& ddyk = ddy[k + 1];
    const auto sigma = m.output.scale.array();
    for (int g = 0; g < count; ++g) {
      const auto so = sigma * o.col(g).array();
      const auto sdo = sigma * o.col(count + g).array();
      const auto sddo = sigma * o.col(2 * count + g).array();
      if (kind_ == TargetKind::kNaive) {
        yk.col(g) = m.output.shift + so.matrix();
        dyk.col(g) = sdo.matrix();
        ddyk.col(g) = sddo.matrix();
      } else {
        const ocp::Derivatives2 s = ocp::BoundaryScaling(xi[g]);
        yk.col(g) = (s.value * so).matrix();
        dyk.col(g) = (s.d1 * so + s.value * sdo).matrix();
        ddyk.col(g) = (s.d2 * so + 2.0 * s.d1 * sdo + s.value * sddo).matrix();
      }
    }
  }

  TargetKind kind_;
  int n_, capacity_;
  std::vector<Member> members_;
  std::vector<Eigen::MatrixXd> act_;  // per layer: size_l x 3 capacity
};

class GpPredictor final : public CandidatePredictor {
 public:
  GpPredictor(const GpRegressor& gp, int samples, int features, unsigned seed, int capacity)
      : n_(gp.nv()), samples_(samples), features_(features), output_(gp.output) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> normal;
    for (const Svgp& svgp : gp.joints) {
      const SvgpState s = svgp.State();
      Joint j;
      const GpHyperparameters& h = s.hyperparameters;
      j.boundary = h.boundary_scaling;
      j.sf2 = std::exp(h.log_signal_variance);
      const int d = static_cast<int>(h.log_lengthscales.size());
      j.w = (gp.input.scale.array() * h.log_lengthscales.array().exp()).inverse();
      j.u = s.inducing.array().rowwise() * j.w.transpose();
      const int mm = static_cast<int>(s.inducing.rows());
      j.cz.resize(mm);
      for (int m = 0; m < mm; ++m) {
        j.cz(m) = j.sf2 * (j.boundary ? ocp::BoundaryScaling(s.inducing(m, 0)).value : 1.0);
      }
      // Kmm = L L^T, B = C C^T: Sigma^-1 = L^-T B^-1 L^-1, so W = L^-T C^-T has W W^T =
      // Sigma^-1 and Kmm^-1 - Sigma^-1 = L^-T (I - B^-1) L^-1.
      const Eigen::LLT<Eigen::MatrixXd> kmm(s.kmm), b(s.b);
      Eigen::MatrixXd w_mat = Eigen::MatrixXd::Identity(mm, mm);
      b.matrixU().solveInPlace(w_mat);    // C^-T
      kmm.matrixU().solveInPlace(w_mat);  // L^-T C^-T
      Eigen::MatrixXd binv = b.solve(Eigen::MatrixXd::Identity(mm, mm));
      Eigen::MatrixXd p = Eigen::MatrixXd::Identity(mm, mm) - binv;
      kmm.matrixU().solveInPlace(p);                     // L^-T (I - B^-1)
      kmm.matrixL().solveInPlace<Eigen::OnTheRight>(p);  // ... L^-1
      j.p = 0.5 * (p + p.transpose());
      j.aug.resize(mm, samples + 1);
      j.aug.col(0) = s.alpha;
      // Prior sample functions by random Fourier features of the RBF part:
      //   h_s(x) = sf sqrt(2 / F) sum_f cos(omega_f . u(x) + b_f),  omega ~ N(0, I), b ~ U(0, 2 pi)
      // in the scaled inputs u = x / (scale l); g_s = s(xi) h_s.
      const int f = features;
      j.omega.resize(samples * f, d);
      j.phase.resize(samples * f);
      std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI);
      for (int r = 0; r < samples * f; ++r) {
        for (int c = 0; c < d; ++c) j.omega(r, c) = normal(rng);
        j.phase(r) = angle(rng);
      }
      j.amplitude = f > 0 ? std::sqrt(j.sf2 * 2.0 / f) : 0.0;
      for (int c = 1; c <= samples; ++c) {
        Eigen::VectorXd eps(mm);
        for (int m = 0; m < mm; ++m) eps(m) = normal(rng);
        // Pathwise update: f_s = g_s + k(., Z) Kmm^-1 (u_s - g_s(Z)), u_s ~ q(u), so
        // Kmm^-1 u_s = alpha + W eps.
        j.aug.col(c) = s.alpha + w_mat * eps;
        if (f > 0) {
          Eigen::VectorXd gz(mm);
          for (int m = 0; m < mm; ++m) {
            const double sz = j.boundary ? ocp::BoundaryScaling(s.inducing(m, 0)).value : 1.0;
            const Eigen::ArrayXd theta =
                (j.omega.middleRows((c - 1) * f, f) * j.u.row(m).transpose()).array() +
                j.phase.segment((c - 1) * f, f).array();
            gz(m) = sz * j.amplitude * theta.cos().sum();
          }
          j.aug.col(c) -= kmm.solve(gz);
        }
      }
      j.task_phase.resize(samples * f);
      j.dist.resize(mm);
      j.k.resize(capacity, mm);
      j.dk.resize(capacity, mm);
      j.ddk.resize(capacity, mm);
      joints_.push_back(std::move(j));
    }
    out_.resize(capacity, samples + 1);
    dout_.resize(capacity, samples + 1);
    ddout_.resize(capacity, samples + 1);
    // Joints may have different numbers of inducing inputs (a warm-start refit).
    Eigen::Index inducing = 0;
    for (const Joint& j : joints_) inducing = std::max(inducing, j.u.rows());
    kp_.resize(capacity, inducing);
    Allocate(num_candidates() + 1, n_, capacity);  // + the polished slot
  }

  int num_candidates() const override { return samples_ + 1; }
  std::string CandidateName(int c) const override {
    return c == 0 ? "mean" : "sample " + std::to_string(c);
  }

  void SetTask(const ocp::Task& task) override {
    for (Joint& j : joints_) {
      // Squared scaled distance over the task inputs (q0, qf, tf) to every inducing point.
      j.dist.setZero();
      const int d = static_cast<int>(j.w.size());
      for (int i = 1; i < d; ++i) {
        const double raw = i <= n_ ? task.q0(i - 1) : i <= 2 * n_ ? task.qf(i - 1 - n_) : task.tf;
        j.dist += (j.u.col(i).array() - raw * j.w(i)).square().matrix();
      }
      j.task_phase = j.phase;
      for (int i = 1; i < d; ++i) {
        const double raw = i <= n_ ? task.q0(i - 1) : i <= 2 * n_ ? task.qf(i - 1 - n_) : task.tf;
        j.task_phase += j.omega.col(i) * (raw * j.w(i));
      }
    }
  }

  void EvaluateAll(const double* xi, int count) override { Evaluate(-1, xi, count); }
  void EvaluateOne(int c, const double* xi, int count) override { Evaluate(c, xi, count); }

  void StdDev(int count, Eigen::Ref<Eigen::MatrixXd> std_dev) override {
    for (int i = 0; i < n_; ++i) {
      const Joint& j = joints_[i];
      auto kp = kp_.topLeftCorner(count, j.u.rows());
      kp.noalias() = j.k.topRows(count) * j.p;
      for (int g = 0; g < count; ++g) {
        const double s = j.boundary ? ocp::BoundaryScaling(xi_last_[g]).value : 1.0;
        const double var = j.sf2 * s * s - kp.row(g).dot(j.k.row(g));
        std_dev(i, g) = output_.scale(i) * std::sqrt(std::max(var, 0.0));
      }
    }
  }

 private:
  struct Joint {
    bool boundary = true;
    double sf2 = 1.0;
    Eigen::ArrayXd w;            // 1 / (input scale * lengthscale), per input column
    Eigen::MatrixXd u;           // M x d: scaled inducing inputs
    Eigen::VectorXd cz;          // sf2 s(xi_z)
    Eigen::MatrixXd aug;         // M x (S + 1): alpha, alpha + W eps_s
    Eigen::MatrixXd p;           // Kmm^-1 - Sigma^-1
    Eigen::VectorXd dist;        // per task
    Eigen::MatrixXd k, dk, ddk;  // capacity x M
    Eigen::MatrixXd omega;       // (S F) x d: prior-sample frequencies (scaled inputs)
    Eigen::VectorXd phase;       // S F
    Eigen::VectorXd task_phase;  // per task: omega[:, 1:] u_task + phase
    double amplitude = 0.0;      // sf sqrt(2 / F)
  };

  void Evaluate(int only, const double* xi, int count) {
    xi_last_ = xi;
    for (int i = 0; i < n_; ++i) {
      Joint& j = joints_[i];
      const int mm = static_cast<int>(j.u.rows());
      const double w0 = j.w(0);
      for (int g = 0; g < count; ++g) {
        const ocp::Derivatives2 s =
            j.boundary ? ocp::BoundaryScaling(xi[g]) : ocp::Derivatives2{1.0, 0.0, 0.0};
        const double a = xi[g] * w0;
        for (int m = 0; m < mm; ++m) {
          const double diff = a - j.u(m, 0);
          const double e = j.cz(m) * std::exp(-0.5 * (diff * diff + j.dist(m)));
          const double gam = -diff * w0;  // d exponent / d xi
          const double de = e * gam, dde = e * (gam * gam - w0 * w0);
          j.k(g, m) = s.value * e;
          j.dk(g, m) = s.d1 * e + s.value * de;
          j.ddk(g, m) = s.d2 * e + 2.0 * s.d1 * de + s.value * dde;
        }
      }
      const int first = only < 0 ? 0 : only;
      const int cols = only < 0 ? samples_ + 1 : 1;
      out_.topLeftCorner(count, cols).noalias() =
          j.k.topRows(count) * j.aug.middleCols(first, cols);
      dout_.topLeftCorner(count, cols).noalias() =
          j.dk.topRows(count) * j.aug.middleCols(first, cols);
      ddout_.topLeftCorner(count, cols).noalias() =
          j.ddk.topRows(count) * j.aug.middleCols(first, cols);
      // Prior-sample parts of the sample candidates (c >= 1).
      for (int c = 0; c < cols && features_ > 0; ++c) {
        const int sample = first + c;
        if (sample == 0) continue;
        const int f0 = (sample - 1) * features_;
        for (int g = 0; g < count; ++g) {
          const double a = xi[g] * w0;
          double h = 0.0, dh = 0.0, ddh = 0.0;
          for (int q = f0; q < f0 + features_; ++q) {
            const double om = j.omega(q, 0) * w0;  // d theta / d xi
            const double theta = j.omega(q, 0) * a + j.task_phase(q);
            double sn, cs;
            ::sincos(theta, &sn, &cs);
            h += cs;
            dh -= om * sn;
            ddh -= om * om * cs;
          }
          h *= j.amplitude;
          dh *= j.amplitude;
          ddh *= j.amplitude;
          const ocp::Derivatives2 sx =
              j.boundary ? ocp::BoundaryScaling(xi[g]) : ocp::Derivatives2{1.0, 0.0, 0.0};
          out_(g, c) += sx.value * h;
          dout_(g, c) += sx.d1 * h + sx.value * dh;
          ddout_(g, c) += sx.d2 * h + 2.0 * sx.d1 * dh + sx.value * ddh;
        }
      }
      const double sh = output_.shift(i), sc = output_.scale(i);
      for (int c = 0; c < cols; ++c) {
        for (int g = 0; g < count; ++g) {
          y[first + c](i, g) = sh + sc * out_(g, c);
          dy[first + c](i, g) = sc * dout_(g, c);
          ddy[first + c](i, g) = sc * ddout_(g, c);
        }
      }
    }
  }

  int n_, samples_, features_;
  Normalizer output_;
  std::vector<Joint> joints_;
  Eigen::MatrixXd out_, dout_, ddout_, kp_;
  const double* xi_last_ = nullptr;
};

}  // namespace

namespace {

// s(xi) P_k(2 xi - 1), k < count, with both xi-derivatives (Legendre recurrence in x = 2 xi - 1).
void PolishBasis(double xi, int count, double* d, double* dd, double* ddd) {
  const ocp::Derivatives2 s = ocp::BoundaryScaling(xi);
  const double x = 2.0 * xi - 1.0;
  double p0 = 1.0, p0x = 0.0, p0xx = 0.0, p1 = x, p1x = 1.0, p1xx = 0.0;
  for (int k = 0; k < count; ++k) {
    const double p = k == 0 ? p0 : p1, px = 2.0 * (k == 0 ? p0x : p1x),
                 pxx = 4.0 * (k == 0 ? p0xx : p1xx);
    d[k] = s.value * p;
    dd[k] = s.d1 * p + s.value * px;
    ddd[k] = s.d2 * p + 2.0 * s.d1 * px + s.value * pxx;
    if (k >= 1) {  // advance: p0 <- P_k, p1 <- P_{k+1}
      const double n = k;
      const double p2 = ((2 * n + 1) * x * p1 - n * p0) / (n + 1);
      const double p2x = p0x + (2 * n + 1) * p1;
      const double p2xx = p0xx + (2 * n + 1) * p1x;
      p0 = p1, p0x = p1x, p0xx = p1xx;
      p1 = p2, p1x = p2x, p1xx = p2xx;
    }
  }
}

constexpr int kMaxPolishBasis = 8;

}  // namespace

struct Planner::DynamicsScratch {
  explicit DynamicsScratch(const dynamics::Model& model)
      : data(model), q(model.nv()), v(model.nv()), a(model.nv()), mv(model.nv()) {}
  dynamics::Data data;
  Eigen::VectorXd q, v, a, mv;
};

const char* PlanStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kInvalidTask:
      return "invalid task";
    case PlanStatus::kModelMismatch:
      return "model mismatch";
    case PlanStatus::kNumericalFailure:
      return "numerical failure";
  }
  return "unknown";
}

bool PlannerOptions::IsValid(std::string* error) const {
  std::ostringstream os;
  if (samples < 0)
    os << "samples = " << samples << " must be >= 0";
  else if (prior_features < 0)
    os << "prior_features = " << prior_features << " must be >= 0";
  else if (score_intervals < 1)
    os << "score_intervals = " << score_intervals << " must be >= 1";
  else if (polish_iterations < 0)
    os << "polish_iterations = " << polish_iterations << " must be >= 0";
  else if (polish_basis < 0 || polish_basis > 8)
    os << "polish_basis = " << polish_basis << " must be in [0, 8]";
  else if (!(output_rate_hz >= 0.0) || !std::isfinite(output_rate_hz))
    os << "output rate " << output_rate_hz << " Hz must be finite and >= 0";
  else if (!(max_duration_s > 0.0) || !std::isfinite(max_duration_s))
    os << "max_duration_s = " << max_duration_s << " must be finite and > 0";
  else if (output_rate_hz * max_duration_s > 1e6)
    os << "output of " << output_rate_hz * max_duration_s << " points is too large (> 1e6)";
  else
    return true;
  if (error) *error = os.str();
  return false;
}

Planner::Planner(const dynamics::Model& model, const NnEnsemble& ensemble,
                 const PlannerOptions& options)
    : model_(model), options_(options) {
  if (ensemble.members.empty()) {
    message_ = "the ensemble has no members";
    return;
  }
  residual_ = ensemble.members.front().kind() == TargetKind::kResidual;
  Init(ensemble.robot, ensemble.nv());
  if (status_ == PlanStatus::kOk) {
    predictor_ = std::make_unique<EnsemblePredictor>(ensemble, capacity_);
    result_.energies.resize(predictor_->num_candidates());
    AllocatePolish();
  }
}

Planner::Planner(const dynamics::Model& model, const GpRegressor& gp, const PlannerOptions& options)
    : model_(model), options_(options) {
  if (gp.joints.empty()) {
    message_ = "the GP has no joints";
    return;
  }
  residual_ = gp.kind == TargetKind::kResidual;
  Init(gp.robot, gp.nv());
  if (status_ == PlanStatus::kOk) {
    predictor_ = std::make_unique<GpPredictor>(gp, options_.samples, options_.prior_features,
                                               options_.seed, capacity_);
    result_.energies.resize(predictor_->num_candidates());
    AllocatePolish();
  }
}

Planner::~Planner() = default;
Planner::Planner(Planner&&) noexcept = default;
Planner& Planner::operator=(Planner&&) noexcept = default;

void Planner::Init(const std::string& robot, int nv) {
  std::string why;
  if (!options_.IsValid(&why)) {
    message_ = "invalid planner options: " + why;
    return;
  }
  if (robot != model_.name || nv != model_.nv()) {
    std::ostringstream os;
    os << "the model was trained for the " << robot << " (" << nv << " joints), not the "
       << model_.name << " (" << model_.nv() << " joints)";
    message_ = os.str();
    return;
  }
  const int nodes = ocp::kEnergyGaussPoints * options_.score_intervals;
  unit_nodes_.resize(nodes);
  unit_weights_.resize(nodes);
  ocp::EnergyQuadrature(0.0, 1.0, options_.score_intervals, unit_nodes_, unit_weights_);
  int output = 0;
  if (options_.output_rate_hz > 0.0) {
    output = static_cast<int>(std::ceil(options_.output_rate_hz * options_.max_duration_s)) + 2;
  }
  // Evaluation points: the score nodes, xi = 0 and 1, then (when the output is interpolated) the
  // midpoints between consecutive ones in the first and the last score interval, where the
  // residual, growing from s(0) = s'(0) = 0, bends most.
  std::vector<double> points(unit_nodes_.data(), unit_nodes_.data() + nodes);
  points.push_back(0.0);
  points.push_back(1.0);
  if (options_.output_rate_hz > 0.0 && !options_.exact_output) {
    std::vector<double> sorted = points;
    std::sort(sorted.begin(), sorted.end());
    const double end_interval = 1.0 / options_.score_intervals;
    for (size_t j = 0; j + 1 < sorted.size(); ++j) {
      // The nodes lie strictly inside their intervals: a gap is in an end interval or not.
      if (sorted[j + 1] <= end_interval || sorted[j] >= 1.0 - end_interval) {
        points.push_back(0.5 * (sorted[j] + sorted[j + 1]));
      }
    }
  }
  evaluated_ = static_cast<int>(points.size());
  eval_xi_ = Eigen::Map<const Eigen::VectorXd>(points.data(), evaluated_);
  capacity_ = std::max(evaluated_, output);
  // Knots: the evaluation points in increasing order.
  knot_col_.resize(evaluated_);
  for (int j = 0; j < evaluated_; ++j) knot_col_(j) = j;
  std::sort(knot_col_.data(), knot_col_.data() + evaluated_,
            [&](int a, int b) { return points[a] < points[b]; });
  knot_xi_.resize(evaluated_);
  for (int j = 0; j < evaluated_; ++j) knot_xi_(j) = points[knot_col_(j)];
  const int n = model_.nv();
  pq_.resize(n, capacity_);
  pv_.resize(n, capacity_);
  pa_.resize(n, capacity_);
  xi_.resize(capacity_);
  dyn_ = std::make_unique<DynamicsScratch>(model_);
  task_.q0 = Eigen::VectorXd::Zero(n);
  task_.qf = Eigen::VectorXd::Zero(n);
  task_.tf = 1.0;
  result_.node_t.resize(nodes);
  result_.node_std.resize(n, nodes);
  result_.t.resize(output);
  result_.q.resize(n, output);
  result_.v.resize(n, output);
  result_.a.resize(n, output);
  status_ = PlanStatus::kOk;
}

int Planner::num_candidates() const { return predictor_ ? predictor_->num_candidates() : 0; }
std::string Planner::CandidateName(int c) const {
  if (!predictor_) return "";
  if (c == kPolished) return "polished " + predictor_->CandidateName(std::max(0, result_.best));
  return predictor_->CandidateName(c);
}
int Planner::Slot(int c) const { return c == kPolished ? num_candidates() : c; }

void Planner::AllocatePolish() {
  const int n = model_.nv(), m = num_polish_directions();
  for (Eigen::MatrixXd* d : {&dir_q_, &dir_v_, &dir_a_, &jac_, &rjac_}) d->resize(n, m);
  polish_basis_ = Eigen::MatrixXd::Zero(n, options_.polish_basis);
  normal_.resize(m, m);
  factor_.resize(m, m);
  gradient_.resize(m);
  step_ = Eigen::VectorXd::Zero(m);
  trial_.resize(m);
  polish_scale_ = Eigen::VectorXd::Ones(n);
  polish_weight_ = Eigen::VectorXd::Zero(num_candidates());
}

void Planner::Combine(const double* xi, int count) const {
  const int b = result_.best, out = Slot(kPolished), basis = options_.polish_basis;
  std::vector<Eigen::MatrixXd>* slots[3] = {&predictor_->y, &predictor_->dy, &predictor_->ddy};
  for (std::vector<Eigen::MatrixXd>* y : slots) {
    std::vector<Eigen::MatrixXd>& v = *y;
    v[out].leftCols(count) = polish_scale_.asDiagonal() * v[b].leftCols(count);
    for (int k = 0; k < num_candidates(); ++k) {
      if (k == b || polish_weight_(k) == 0.0) continue;
      v[out].leftCols(count) += polish_weight_(k) * (v[k].leftCols(count) - v[b].leftCols(count));
    }
  }
  if (basis == 0 || polish_basis_.isZero(0.0)) return;
  double d[3][kMaxPolishBasis];
  for (int g = 0; g < count; ++g) {
    PolishBasis(xi[g], basis, d[0], d[1], d[2]);
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < basis; ++k) (*slots[r])[out].col(g) += d[r][k] * polish_basis_.col(k);
    }
  }
}
bool Planner::residual() const { return residual_; }

bool Planner::ValidTask(const ocp::Task& task) const {
  const int n = model_.nv();
  if (task.q0.size() != n || task.qf.size() != n) return false;
  if (!std::isfinite(task.tf) || !(task.tf > 0.0)) return false;
  for (int i = 0; i < n; ++i) {
    const dynamics::JointLimits& l = model_.limits[i];
    for (double q : {task.q0(i), task.qf(i)}) {
      if (!std::isfinite(q) || q < l.lower || q > l.upper) return false;
    }
  }
  if (options_.output_rate_hz > 0.0 && task.tf > options_.max_duration_s) return false;
  return true;
}

std::string Planner::DescribeInvalidTask(const ocp::Task& task) const {
  std::string why;
  if (!ocp::CheckTask(model_, task, &why)) return why;
  if (options_.output_rate_hz > 0.0 && task.tf > options_.max_duration_s) {
    std::ostringstream os;
    os << "tf = " << task.tf << " s is longer than the planner's output capacity of "
       << options_.max_duration_s << " s";
    return os.str();
  }
  return "";
}

void Planner::ToTrajectory(const double* xi, int count, Eigen::Ref<Eigen::MatrixXd> q,
                           Eigen::Ref<Eigen::MatrixXd> v, Eigen::Ref<Eigen::MatrixXd> a) const {
  const double tf = task_.tf;
  for (int g = 0; g < count; ++g) {
    if (residual_) {
      const ocp::Derivatives2 h = ocp::CubicBlend(xi[g]);
      q.col(g) += task_.q0 + h.value * (task_.qf - task_.q0);
      v.col(g) = (v.col(g) + h.d1 * (task_.qf - task_.q0)) / tf;
      a.col(g) = (a.col(g) + h.d2 * (task_.qf - task_.q0)) / (tf * tf);
    } else {
      v.col(g) /= tf;
      a.col(g) /= tf * tf;
    }
  }
}

void Planner::EvaluateCandidate(int c, const double* t, int count, Eigen::Ref<Eigen::MatrixXd> q,
                                Eigen::Ref<Eigen::MatrixXd> v,
                                Eigen::Ref<Eigen::MatrixXd> a) const {
  const double tf = task_.tf;
  for (int g = 0; g < count; ++g) xi_(g) = std::min(1.0, std::max(0.0, t[g] / tf));
  if (c == kPolished) {
    // The combination needs the best candidate, and the others only as polish directions.
    if (options_.polish_candidates) {
      predictor_->EvaluateAll(xi_.data(), count);
    } else {
      predictor_->EvaluateOne(result_.best, xi_.data(), count);
    }
    Combine(xi_.data(), count);
  } else {
    predictor_->EvaluateOne(c, xi_.data(), count);
  }
  const int slot = Slot(c);
  q.leftCols(count) = predictor_->y[slot].leftCols(count);
  v.leftCols(count) = predictor_->dy[slot].leftCols(count);
  a.leftCols(count) = predictor_->ddy[slot].leftCols(count);
  ToTrajectory(xi_.data(), count, q, v, a);
}

double Planner::Score(int c) const {
  DynamicsScratch& s = *dyn_;
  const double tf = task_.tf;
  const int n = model_.nv();
  const int nodes = static_cast<int>(unit_nodes_.size());
  double energy = 0.0;
  for (int g = 0; g < nodes; ++g) {
    const ocp::Derivatives2 h = ocp::CubicBlend(unit_nodes_(g));
    if (c < 0 || residual_) {
      s.q = task_.q0 + h.value * (task_.qf - task_.q0);
      s.v = (h.d1 / tf) * (task_.qf - task_.q0);
      s.a = (h.d2 / (tf * tf)) * (task_.qf - task_.q0);
    } else {
      s.q.setZero();
      s.v.setZero();
      s.a.setZero();
    }
    if (c >= 0) {
      s.q += predictor_->y[c].col(g);
      s.v += predictor_->dy[c].col(g) / tf;
      s.a += predictor_->ddy[c].col(g) / (tf * tf);
    }
    const Eigen::VectorXd& u = dynamics::Rnea(model_, s.data, s.q, s.v, s.a);
    double power = s.v.dot(s.data.tau_friction);
    for (int i = 0; i < n; ++i) power += model_.actuators[i].r * u(i) * u(i);
    energy += unit_weights_(g) * tf * power;
  }
  if (c >= 0 && !residual_) {
    // The naive models do not start or end at q0, qf, nor at rest.
    for (int k = 0; k < 2; ++k) {
      s.q = predictor_->y[c].col(nodes + k);
      s.v = predictor_->dy[c].col(nodes + k) / tf;
      s.mv.noalias() = dynamics::ComputeMassMatrix(model_, s.data, s.q) * s.v;
      const double end = 0.5 * s.v.dot(s.mv) + dynamics::PotentialEnergy(model_, s.data, s.q);
      energy += k == 0 ? -end : end;
    }
  } else {
    energy += task_potential_;
  }
  return energy;
}

int Planner::num_polish_span() const {
  return options_.polish_candidates ? num_candidates() - 1 : 0;
}

int Planner::num_polish_directions() const {
  return model_.nv() + num_polish_span() + model_.nv() * options_.polish_basis;
}

void Planner::SetCombination(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const int n = model_.nv(), candidates = num_candidates(), b = result_.best;
  const int basis = options_.polish_basis, first_basis = n + num_polish_span();
  polish_scale_ = Eigen::VectorXd::Ones(n) + x.head(n);
  for (int k = 0, col = n; k < candidates; ++k) {
    polish_weight_(k) = k == b || !options_.polish_candidates ? 0.0 : x(col);
    if (k != b && options_.polish_candidates) ++col;
  }
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < basis; ++k) polish_basis_(j, k) = x(first_basis + j * basis + k);
  }
  Combine(eval_xi_.data(), evaluated_);
}

void Planner::PolishModel(int at) const {
  DynamicsScratch& s = *dyn_;
  const int n = model_.nv(), candidates = num_candidates(), b = result_.best;
  const int basis = options_.polish_basis, first_basis = n + num_polish_span();
  const int nodes = static_cast<int>(unit_nodes_.size());
  const double tf = task_.tf;
  const std::vector<Eigen::MatrixXd>& y = predictor_->y;
  const std::vector<Eigen::MatrixXd>& dy = predictor_->dy;
  const std::vector<Eigen::MatrixXd>& ddy = predictor_->ddy;
  // E(x + dx) ~ E(x) + g^T dx + dx^T H dx / 2 with u ~ u(x) + J dx (J from d tau / d(q, v, a)):
  // g = 2 sum W J^T R u(x) + sum W phi'(v) dv/dx exactly (phi = v tau_f(v) the friction power,
  // W the node weight; the potential-energy term is constant), H = 2 sum W J^T R J + sum W
  // 2 tau_f'(v) (dv/dx)^T dv/dx (Gauss-Newton).
  normal_.setZero();
  gradient_.setZero();
  dir_q_.setZero();
  dir_v_.setZero();
  dir_a_.setZero();
  double d[3][kMaxPolishBasis];
  for (int g = 0; g < nodes; ++g) {
    const ocp::Derivatives2 h = ocp::CubicBlend(unit_nodes_(g));
    s.q = task_.q0 + h.value * (task_.qf - task_.q0) + y[at].col(g);
    s.v = ((task_.qf - task_.q0) * h.d1 + dy[at].col(g)) / tf;
    s.a = ((task_.qf - task_.q0) * h.d2 + ddy[at].col(g)) / (tf * tf);
    dynamics::ComputeRneaDerivatives(model_, s.data, s.q, s.v, s.a);
    for (int j = 0; j < n; ++j) {
      dir_q_(j, j) = y[b](j, g);
      dir_v_(j, j) = dy[b](j, g) / tf;
      dir_a_(j, j) = ddy[b](j, g) / (tf * tf);
    }
    for (int k = 0, col = n; k < candidates && options_.polish_candidates; ++k) {
      if (k == b) continue;
      dir_q_.col(col) = y[k].col(g) - y[b].col(g);
      dir_v_.col(col) = (dy[k].col(g) - dy[b].col(g)) / tf;
      dir_a_.col(col) = (ddy[k].col(g) - ddy[b].col(g)) / (tf * tf);
      ++col;
    }
    PolishBasis(unit_nodes_(g), basis, d[0], d[1], d[2]);
    for (int j = 0, col = first_basis; j < n; ++j) {
      for (int k = 0; k < basis; ++k, ++col) {
        dir_q_(j, col) = d[0][k];
        dir_v_(j, col) = d[1][k] / tf;
        dir_a_(j, col) = d[2][k] / (tf * tf);
      }
    }
    jac_.noalias() = s.data.dtau_dq * dir_q_;
    jac_.noalias() += s.data.dtau_dv * dir_v_;
    jac_.noalias() += s.data.M * dir_a_;
    const double w = unit_weights_(g) * tf;
    for (int i = 0; i < n; ++i) {
      const dynamics::Actuator& act = model_.actuators[i];
      rjac_.row(i) = (2.0 * w * act.r) * jac_.row(i);
      gradient_.noalias() += (s.data.tau(i) * 2.0 * w * act.r) * jac_.row(i).transpose();
      const double vi = s.v(i), dfric = act.FrictionTorqueDerivative(vi);
      gradient_.noalias() +=
          (w * (s.data.tau_friction(i) + vi * dfric)) * dir_v_.row(i).transpose();
      normal_.noalias() += (2.0 * w * dfric) * dir_v_.row(i).transpose() * dir_v_.row(i);
    }
    normal_.noalias() += jac_.transpose() * rjac_;
  }
}

void Planner::Polish() {
  PlanResult& res = result_;
  step_.setZero();  // x: r(x) = r_b + sum_j x_j d_j, linear in x; x = 0 is the best candidate
  for (int iteration = 0; iteration < options_.polish_iterations; ++iteration) {
    PolishModel(iteration == 0 ? res.best : Slot(kPolished));
    // A small ridge keeps the solve defined when directions coincide (equal members, say).
    factor_ = normal_;
    factor_.diagonal().array() += 1e-9 * std::max(normal_.diagonal().maxCoeff(), 1e-300);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(factor_);
    if (llt.info() != Eigen::Success) break;
    gradient_ = -gradient_;
    llt.solveInPlace(gradient_);  // dx
    if (!gradient_.allFinite()) break;
    bool improved = false;
    for (int attempt = 0; attempt < 3 && !improved; ++attempt, gradient_ *= 0.5) {
      trial_ = step_ + gradient_;
      SetCombination(trial_);
      const double e = Score(Slot(kPolished));
      if (std::isfinite(e) && e < res.energy_j) {
        res.energy_j = e;
        res.returned = kPolished;
        step_ = trial_;
        improved = true;
      }
    }
    if (!improved) break;
  }
  if (res.returned == kPolished) SetCombination(step_);  // the slot holds the last trial
}

Eigen::VectorXd Planner::PolishGradient() const {
  if (result_.status != PlanStatus::kOk || !residual_) return {};
  predictor_->EvaluateAll(eval_xi_.data(), evaluated_);  // the slots may hold other points
  PolishModel(result_.best);
  Eigen::VectorXd g = gradient_;
  if (result_.returned == kPolished) SetCombination(step_);
  return g;
}

double Planner::ScoreCombination(const Eigen::VectorXd& x) const {
  if (result_.status != PlanStatus::kOk || !residual_ || x.size() != num_polish_directions()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  predictor_->EvaluateAll(eval_xi_.data(), evaluated_);  // the slots may hold other points
  SetCombination(x);
  const double e = Score(Slot(kPolished));
  if (result_.returned == kPolished) SetCombination(step_);
  return e;
}

PlanStatus Planner::Plan(const ocp::Task& task) noexcept {
  const auto start = std::chrono::steady_clock::now();
  PlanResult& res = result_;
  res.best = -1;
  res.points = 0;
  if (status_ != PlanStatus::kOk) return res.status = status_;
  if (!ValidTask(task)) return res.status = PlanStatus::kInvalidTask;
  task_.q0 = task.q0;
  task_.qf = task.qf;
  task_.tf = task.tf;
  const double tf = task.tf;
  const int n = model_.nv();
  const int nodes = static_cast<int>(unit_nodes_.size());
  const int candidates = predictor_->num_candidates();

  predictor_->SetTask(task_);
  // Every candidate at the score nodes and both ends (columns nodes, nodes + 1).
  xi_.head(evaluated_) = eval_xi_;
  predictor_->EvaluateAll(xi_.data(), evaluated_);
  res.node_t = unit_nodes_ * tf;

  // Scores: the prior (c = -1) and every candidate, by the energy identity of the oracle
  // (min_energy_problem.h): with u = M a + C v + g + tau_f,
  //     E = int (u^T R u + v^T tau_f) dt + V(q(tf)) - V(q(0)) + T(tf) - T(0),
  // V the potential and T = v^T M v / 2 the kinetic energy: int v^T g dt = V(q(tf)) - V(q(0))
  // exactly, and the zero-mean oscillating part v^T (M a + C v), which a coarse quadrature
  // resolves worst, integrates to T(tf) - T(0). T(0) = T(tf) = 0 and the ends are q0, qf for the
  // prior and the residual models.
  DynamicsScratch& s = *dyn_;
  task_potential_ = dynamics::PotentialEnergy(model_, s.data, task_.qf) -
                    dynamics::PotentialEnergy(model_, s.data, task_.q0);
  bool finite = true;
  res.prior_energy_j = 0.0;
  for (int c = -1; c < candidates; ++c) {
    const double energy = Score(c);
    finite = finite && std::isfinite(energy);
    if (c < 0) {
      res.prior_energy_j = energy;
    } else {
      res.energies(c) = energy;
    }
  }
  if (!finite) return res.status = PlanStatus::kNumericalFailure;

  predictor_->StdDev(nodes, res.node_std);
  res.uncertainty = std::sqrt(res.node_std.squaredNorm() / (static_cast<double>(n) * nodes));

  Eigen::Index best = 0;
  res.energies.minCoeff(&best);
  res.best = static_cast<int>(best);
  res.energy_j = res.energies(best);
  res.mean_energy_j = res.energies(0);
  res.candidate_energy_j = res.energy_j;
  res.returned = res.best;
  if (options_.polish_iterations > 0 && residual_) Polish();
  res.saving = (res.prior_energy_j - res.energy_j) / std::abs(res.prior_energy_j);

  // Boundary conditions of the returned trajectory, from its evaluation at xi = 0 and 1.
  const int slot = Slot(res.returned);
  pq_.leftCols(2) = predictor_->y[slot].middleCols(nodes, 2);
  pv_.leftCols(2) = predictor_->dy[slot].middleCols(nodes, 2);
  pa_.leftCols(2) = predictor_->ddy[slot].middleCols(nodes, 2);
  ToTrajectory(xi_.data() + nodes, 2, pq_.leftCols(2), pv_.leftCols(2), pa_.leftCols(2));
  res.boundary_error = std::max(
      {(pq_.col(0) - task_.q0).cwiseAbs().maxCoeff(), (pq_.col(1) - task_.qf).cwiseAbs().maxCoeff(),
       pv_.col(0).cwiseAbs().maxCoeff(), pv_.col(1).cwiseAbs().maxCoeff()});

  if (options_.output_rate_hz > 0.0) {
    const double rate = options_.output_rate_hz;
    const int steps = std::max(1, static_cast<int>(std::ceil(tf * rate - 1e-9)));
    res.points = steps + 1;
    for (int k = 0; k <= steps; ++k) res.t(k) = k == steps ? tf : k / rate;
    if (options_.exact_output) {
      EvaluateCandidate(res.returned, res.t.data(), res.points, res.q.leftCols(res.points),
                        res.v.leftCols(res.points), res.a.leftCols(res.points));
    } else {
      // xi of the output points into xi_ (the knots' own values are kept in knot_xi_).
      for (int k = 0; k < res.points; ++k) xi_(k) = std::min(1.0, res.t(k) / tf);
      xi_(res.points - 1) = 1.0;
      QuinticHermite(knot_xi_.data(), knot_col_.data(), evaluated_, predictor_->y[slot],
                     predictor_->dy[slot], predictor_->ddy[slot], xi_.data(), res.points,
                     res.q.leftCols(res.points), res.v.leftCols(res.points),
                     res.a.leftCols(res.points));
      ToTrajectory(xi_.data(), res.points, res.q.leftCols(res.points), res.v.leftCols(res.points),
                   res.a.leftCols(res.points));
    }
  }
  res.plan_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res.status = PlanStatus::kOk;
}

namespace {

class CandidateTrajectoryView final : public ocp::Trajectory {
 public:
  CandidateTrajectoryView(const Planner* planner, int candidate)
      : planner_(planner), candidate_(candidate) {}
  int nv() const override { return planner_->model().nv(); }
  double tf() const override { return planner_->task().tf; }
  void Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                Eigen::Ref<Eigen::VectorXd> a) const override {
    const int n = nv();
    planner_->EvaluateCandidate(candidate_, &t, 1, Eigen::Map<Eigen::MatrixXd>(q.data(), n, 1),
                                Eigen::Map<Eigen::MatrixXd>(v.data(), n, 1),
                                Eigen::Map<Eigen::MatrixXd>(a.data(), n, 1));
  }

 private:
  const Planner* planner_;
  int candidate_;
};

}  // namespace

std::unique_ptr<ocp::Trajectory> Planner::CandidateTrajectory(int candidate) const {
  return std::make_unique<CandidateTrajectoryView>(this, candidate);
}

ocp::OracleSolution Planner::Refine(const dynamics::Robot& robot,
                                    const RefineOptions& options) const {
  const ocp::MinEnergyOracle oracle(robot, options.oracle);
  const std::unique_ptr<ocp::Trajectory> warm =
      CandidateTrajectory(result_.returned == kPolished ? kPolished : std::max(0, result_.best));
  return oracle.Solve(task_, *warm);
}

TargetKind AnyModel::target() const {
  return ensemble ? ensemble->members.front().kind() : gp->kind;
}

AnyModel LoadAnyModel(const std::string& path) {
  AnyModel m;
  m.kind = model_file::Kind(path);
  if (m.kind == "nn-ensemble") {
    m.ensemble = std::make_shared<NnEnsemble>(LoadEnsemble(path));
  } else if (m.kind == "svgp") {
    m.gp = std::make_shared<GpRegressor>(LoadGp(path));
  } else {
    throw ModelFileError("model file '" + path + "' has the unknown kind '" + m.kind +
                         "' (this build reads nn-ensemble and svgp)");
  }
  return m;
}

Planner MakePlanner(const dynamics::Model& model, const AnyModel& regressor,
                    const PlannerOptions& options) {
  if (regressor.ensemble) return Planner(model, *regressor.ensemble, options);
  return Planner(model, *regressor.gp, options);
}

}  // namespace ecotraj::learning
