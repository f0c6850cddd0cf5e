#include "ecotraj/learning/planner/gp_sample_paths.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <random>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/learning/matmul.h"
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
  Eigen::VectorXd theta, sn, cs;     // S F: one point's prior-feature phases, sin, cos
  Eigen::MatrixXd scaling;           // capacity x 3: s(xi) and its two xi-derivatives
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
    j.om_xi = j.omega.col(0) * j.w(0);
    j.om_xi2 = j.om_xi.array().square().matrix();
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
  ws->scaling.resize(capacity, 3);
  ws->theta.resize(samples_ * features_);
  ws->sn.resize(samples_ * features_);
  ws->cs.resize(samples_ * features_);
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

// `parts` is not used: the sample paths' derivatives share their features with the values.
void GpSamplePaths::Evaluate(int only, const double* xi, int count, PredictorWorkspace* ws,
                             int first_col, PredictionParts /*parts*/) const noexcept {
  GpWorkspace& gw = ws->As<GpWorkspace>();
  for (int i = 0; i < nv(); ++i) {
    const Joint& j = joints_[i];
    GpWorkspace::Joint& w = gw.joints[i];
    const int mm = static_cast<int>(j.u.rows());
    const int cap = static_cast<int>(w.k.rows());
    const double w0 = j.w(0);
    double* sv = gw.scaling.col(0).data();
    double* sd1 = gw.scaling.col(1).data();
    double* sd2 = gw.scaling.col(2).data();
    for (int g = 0; g < count; ++g) {
      const ocp::Derivatives2 s =
          j.boundary ? ocp::BoundaryScaling(xi[g]) : ocp::Derivatives2{1.0, 0.0, 0.0};
      sv[g] = s.value;
      sd1[g] = s.d1;
      sd2[g] = s.d2;
    }
    // Kernel rows, an inducing point (column) at a time: the exponents, exp in one pass, then
    // the values and their xi-derivatives.
    for (int m = 0; m < mm; ++m) {
      double* e = w.k.col(m).data();
      for (int g = 0; g < count; ++g) {
        const double diff = xi[g] * w0 - j.u(m, 0);
        e[g] = -0.5 * (diff * diff + w.dist(m));
      }
      Exp(e, count);
      double* dk = w.dk.col(m).data();
      double* ddk = w.ddk.col(m).data();
      const double cz = j.cz(m), um = j.u(m, 0);
      for (int g = 0; g < count; ++g) {
        const double em = cz * e[g];
        const double gam = -(xi[g] * w0 - um) * w0;  // d exponent / d xi
        const double de = em * gam, dde = em * (gam * gam - w0 * w0);
        e[g] = sv[g] * em;
        dk[g] = sd1[g] * em + sv[g] * de;
        ddk[g] = sd2[g] * em + 2.0 * sd1[g] * de + sv[g] * dde;
      }
    }
    const int first = only < 0 ? 0 : only;
    const int cols = only < 0 ? samples_ + 1 : 1;
    const double* aug = j.aug.col(first).data();
    const int ldo = static_cast<int>(gw.out.rows());
    MatMul(w.k.data(), cap, aug, mm, gw.out.data(), ldo, count, mm, cols);
    MatMul(w.dk.data(), cap, aug, mm, gw.dout.data(), ldo, count, mm, cols);
    MatMul(w.ddk.data(), cap, aug, mm, gw.ddout.data(), ldo, count, mm, cols);
    // Prior-sample parts of the sample candidates (c >= 1): every feature of the samples asked
    // for at one point in one SinCos pass.
    const int s0 = std::max(first, 1), s1 = first + cols;  // samples s0 .. s1 - 1
    if (features_ > 0 && s0 < s1) {
      const int q0 = (s0 - 1) * features_, nq = (s1 - s0) * features_;
      const double* om0 = j.omega.col(0).data();
      const double* phase = w.task_phase.data();
      double* theta = gw.theta.data();
      for (int g = 0; g < count; ++g) {
        const double a = xi[g] * w0;
        for (int q = 0; q < nq; ++q) theta[q] = om0[q0 + q] * a + phase[q0 + q];
        SinCos(theta, gw.sn.data(), gw.cs.data(), nq);
        for (int sample = s0; sample < s1; ++sample) {
          const int qs = (sample - s0) * features_, qg = q0 + qs;
          const auto cs = gw.cs.segment(qs, features_);
          const double h = j.amplitude * cs.sum();
          const double dh =
              -j.amplitude * j.om_xi.segment(qg, features_).dot(gw.sn.segment(qs, features_));
          const double ddh = -j.amplitude * j.om_xi2.segment(qg, features_).dot(cs);
          const int c = sample - first;
          gw.out(g, c) += sv[g] * h;
          gw.dout(g, c) += sd1[g] * h + sv[g] * dh;
          gw.ddout(g, c) += sd2[g] * h + 2.0 * sd1[g] * dh + sv[g] * ddh;
        }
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
    MatMul(w.k.data(), static_cast<int>(w.k.rows()), j.p.data(), mm, gw.kp.data(),
           static_cast<int>(gw.kp.rows()), count, mm, mm);
    for (int g = 0; g < count; ++g) {
      const double s = j.boundary ? ocp::BoundaryScaling(xi[g]).value : 1.0;
      const double var = j.sf2 * s * s - kp.row(g).dot(w.k.row(g));
      std_dev(i, g) = output_.scale(i) * std::sqrt(std::max(var, 0.0));
    }
  }
}

}  // namespace ecotraj::learning
