#include "ecotraj/learning/planner/gp_sample_paths.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <random>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {
namespace {

struct GpWorkspace final : PredictorWorkspace {
  struct Joint {
    Eigen::VectorXd dist;        // per task: squared scaled distance of the task inputs to Z
    Eigen::VectorXd task_phase;  // per task: omega[:, 1:] u_task + phase
    Eigen::MatrixXd k, dk, ddk;  // capacity x M: kernel rows and their xi-derivatives
  };
  std::vector<Joint> joints;
  Eigen::MatrixXd out, dout, ddout;  // capacity x (S + 1): one joint's normalised outputs
  Eigen::MatrixXd kp;                // capacity x max M
};

// Input i (1..d-1) of a task: q0, qf, tf.
double TaskInput(const ocp::Task& task, int n, int i) {
  return i <= n ? task.q0(i - 1) : i <= 2 * n ? task.qf(i - 1 - n) : task.tf;
}

}  // namespace

GpSamplePaths::GpSamplePaths(const GpRegressor& gp, int samples, int prior_features, unsigned seed)
    : CandidatePredictor(gp.nv(), gp.kind, samples + 1, "sample"),
      samples_(samples),
      features_(prior_features),
      output_(gp.output) {
  if (gp.joints.empty()) throw InvalidArgument("the GP has no joints");
  if (samples < 0 || prior_features < 0) {
    throw InvalidArgument("GP samples and prior features must be >= 0");
  }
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
    // Prior sample functions by random Fourier features of the RBF part, g_s = s(xi) h_s.
    const int f = prior_features;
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
      // Pathwise update: Kmm^-1 u_s = alpha + W eps, minus Kmm^-1 g_s(Z).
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
    joints_.push_back(std::move(j));
  }
}

std::unique_ptr<PredictorWorkspace> GpSamplePaths::MakeWorkspace(int capacity) const {
  auto ws = std::make_unique<GpWorkspace>();
  const int n = nv();
  ws->candidates.assign(num_candidates(), Prediction(n, capacity));
  int max_inducing = 0;
  for (const Joint& j : joints_) {
    const int mm = static_cast<int>(j.u.rows());
    max_inducing = std::max(max_inducing, mm);
    GpWorkspace::Joint w;
    w.dist.resize(mm);
    w.task_phase.resize(samples_ * features_);
    w.k.resize(capacity, mm);
    w.dk.resize(capacity, mm);
    w.ddk.resize(capacity, mm);
    ws->joints.push_back(std::move(w));
  }
  ws->out.resize(capacity, samples_ + 1);
  ws->dout.resize(capacity, samples_ + 1);
  ws->ddout.resize(capacity, samples_ + 1);
  ws->kp.resize(capacity, max_inducing);
  return ws;
}

void GpSamplePaths::SetTask(const ocp::Task& task, PredictorWorkspace* ws) const noexcept {
  GpWorkspace& gw = ws->As<GpWorkspace>();
  const int n = nv();
  for (size_t i = 0; i < joints_.size(); ++i) {
    const Joint& j = joints_[i];
    GpWorkspace::Joint& w = gw.joints[i];
    // Squared scaled distance over the task inputs (q0, qf, tf) to every inducing point.
    w.dist.setZero();
    const int d = static_cast<int>(j.w.size());
    for (int c = 1; c < d; ++c) {
      w.dist += (j.u.col(c).array() - TaskInput(task, n, c) * j.w(c)).square().matrix();
    }
    w.task_phase = j.phase;
    for (int c = 1; c < d; ++c) w.task_phase += j.omega.col(c) * (TaskInput(task, n, c) * j.w(c));
  }
}

void GpSamplePaths::Evaluate(int only, const double* xi, int count, PredictorWorkspace* ws,
                             int first_col) const noexcept {
  GpWorkspace& gw = ws->As<GpWorkspace>();
  for (int i = 0; i < nv(); ++i) {
    const Joint& j = joints_[i];
    GpWorkspace::Joint& w = gw.joints[i];
    const int mm = static_cast<int>(j.u.rows());
    const double w0 = j.w(0);
    for (int g = 0; g < count; ++g) {
      const ocp::Derivatives2 s =
          j.boundary ? ocp::BoundaryScaling(xi[g]) : ocp::Derivatives2{1.0, 0.0, 0.0};
      const double a = xi[g] * w0;
      for (int m = 0; m < mm; ++m) {
        const double diff = a - j.u(m, 0);
        const double e = j.cz(m) * std::exp(-0.5 * (diff * diff + w.dist(m)));
        const double gam = -diff * w0;  // d exponent / d xi
        const double de = e * gam, dde = e * (gam * gam - w0 * w0);
        w.k(g, m) = s.value * e;
        w.dk(g, m) = s.d1 * e + s.value * de;
        w.ddk(g, m) = s.d2 * e + 2.0 * s.d1 * de + s.value * dde;
      }
    }
    const int first = only < 0 ? 0 : only;
    const int cols = only < 0 ? samples_ + 1 : 1;
    gw.out.topLeftCorner(count, cols).noalias() =
        w.k.topRows(count) * j.aug.middleCols(first, cols);
    gw.dout.topLeftCorner(count, cols).noalias() =
        w.dk.topRows(count) * j.aug.middleCols(first, cols);
    gw.ddout.topLeftCorner(count, cols).noalias() =
        w.ddk.topRows(count) * j.aug.middleCols(first, cols);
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
          const double theta = j.omega(q, 0) * a + w.task_phase(q);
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
        gw.out(g, c) += sx.value * h;
        gw.dout(g, c) += sx.d1 * h + sx.value * dh;
        gw.ddout(g, c) += sx.d2 * h + 2.0 * sx.d1 * dh + sx.value * ddh;
      }
    }
    const double sh = output_.shift(i), sc = output_.scale(i);
    for (int c = 0; c < cols; ++c) {
      Prediction& p = gw.candidates[first + c];
      for (int g = 0; g < count; ++g) {
        p.y(i, first_col + g) = sh + sc * gw.out(g, c);
        p.dy(i, first_col + g) = sc * gw.dout(g, c);
        p.ddy(i, first_col + g) = sc * gw.ddout(g, c);
      }
    }
  }
}

void GpSamplePaths::StdDev(const double* xi, int count, PredictorWorkspace* ws,
                           Eigen::Ref<Eigen::MatrixXd> std_dev) const noexcept {
  GpWorkspace& gw = ws->As<GpWorkspace>();
  for (int i = 0; i < nv(); ++i) {
    const Joint& j = joints_[i];
    const GpWorkspace::Joint& w = gw.joints[i];
    const int mm = static_cast<int>(j.u.rows());
    auto kp = gw.kp.topLeftCorner(count, mm);
    kp.noalias() = w.k.topRows(count) * j.p;
    for (int g = 0; g < count; ++g) {
      const double s = j.boundary ? ocp::BoundaryScaling(xi[g]).value : 1.0;
      const double var = j.sf2 * s * s - kp.row(g).dot(w.k.row(g));
      std_dev(i, g) = output_.scale(i) * std::sqrt(std::max(var, 0.0));
    }
  }
}

}  // namespace ecotraj::learning
