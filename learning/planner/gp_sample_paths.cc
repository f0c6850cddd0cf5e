#include "ecotraj/learning/planner/gp_sample_paths.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <random>

#include "ecotraj/dynamics/base/avx2_math.h"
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

// Evaluate's two loops over the nodes, written for the vectoriser and compiled twice (AVX2/FMA
// and the baseline, chosen as matmul.h's kernels are): the kernel rows of one joint, and its prior
// samples' features. Sums of the features run in four partial sums.
#define ECOTRAJ_GP_INLINE inline __attribute__((always_inline))

struct RowsArgs {
  int inducing, count, ld;
  double w0;
  const double *xi, *u0, *dist, *cz, *sv, *sd1, *sd2;  // u0: the inducing inputs' xi column
  double *k, *dk, *ddk;                                // ld x inducing
};

ECOTRAJ_GP_INLINE void RowsBody(const RowsArgs& r) {
  // Locals, not the struct's members: the loops must not reload them after every store.
  const double w0 = r.w0;
  const int count = r.count;
  const double* __restrict xi = r.xi;
  const double* __restrict sv = r.sv;
  const double* __restrict sd1 = r.sd1;
  const double* __restrict sd2 = r.sd2;
  for (int m = 0; m < r.inducing; ++m) {
    // The exponents, exp in one pass, then the values and their xi-derivatives.
    double* e = r.k + static_cast<long>(m) * r.ld;
    const double um = r.u0[m], dm = r.dist[m], cz = r.cz[m];
    for (int g = 0; g < count; ++g) {
      const double diff = xi[g] * w0 - um;
      e[g] = -0.5 * (diff * diff + dm);
    }
    Exp(e, count);
    double* __restrict dk = r.dk + static_cast<long>(m) * r.ld;
    double* __restrict ddk = r.ddk + static_cast<long>(m) * r.ld;
    for (int g = 0; g < count; ++g) {
      const double ex = e[g];
      const double em = cz * ex;
      const double gam = (um - xi[g] * w0) * w0;  // d exponent / d xi
      const double de = em * gam, dde = em * (gam * gam - w0 * w0);
      e[g] = sv[g] * em;
      dk[g] = sd1[g] * em + sv[g] * de;
      ddk[g] = sd2[g] * em + 2.0 * sd1[g] * de + sv[g] * dde;
    }
  }
}

struct FeaturesArgs {
  int count, features, s0, s1, first, q0, ldo;
  double w0, amplitude;
  const double *xi, *om0, *phase, *om_xi, *om_xi2, *sv, *sd1, *sd2;
  double *theta, *sn, *cs, *out, *dout, *ddout;
};

ECOTRAJ_GP_INLINE void FeaturesBody(const FeaturesArgs& r) {
  const int nq = (r.s1 - r.s0) * r.features, nf = r.features;
  const double* __restrict om0 = r.om0 + r.q0;
  const double* __restrict phase = r.phase + r.q0;
  double* __restrict theta = r.theta;
  const double* __restrict sn = r.sn;
  const double* __restrict cs = r.cs;
  for (int g = 0; g < r.count; ++g) {
    const double a = r.xi[g] * r.w0;
    for (int q = 0; q < nq; ++q) theta[q] = om0[q] * a + phase[q];
    SinCos(theta, r.sn, r.cs, nq);
    for (int sample = r.s0; sample < r.s1; ++sample) {
      const int qs = (sample - r.s0) * nf, qg = r.q0 + qs;
      const double *c = cs + qs, *s = sn + qs, *ox = r.om_xi + qg, *ox2 = r.om_xi2 + qg;
      double h4[4] = {0.0, 0.0, 0.0, 0.0}, d4[4] = {0.0, 0.0, 0.0, 0.0};
      double dd4[4] = {0.0, 0.0, 0.0, 0.0};
      int f = 0;
      for (; f + 4 <= nf; f += 4) {
        for (int l = 0; l < 4; ++l) {
          h4[l] += c[f + l];
          d4[l] += ox[f + l] * s[f + l];
          dd4[l] += ox2[f + l] * c[f + l];
        }
      }
      for (int l = 0; f < nf; ++f, ++l) {
        h4[l] += c[f];
        d4[l] += ox[f] * s[f];
        dd4[l] += ox2[f] * c[f];
      }
      const double h = r.amplitude * ((h4[0] + h4[1]) + (h4[2] + h4[3]));
      const double dh = -r.amplitude * ((d4[0] + d4[1]) + (d4[2] + d4[3]));
      const double ddh = -r.amplitude * ((dd4[0] + dd4[1]) + (dd4[2] + dd4[3]));
      const long at = static_cast<long>(sample - r.first) * r.ldo + g;
      r.out[at] += r.sv[g] * h;
      r.dout[at] += r.sd1[g] * h + r.sv[g] * dh;
      r.ddout[at] += r.sd2[g] * h + 2.0 * r.sd1[g] * dh + r.sv[g] * ddh;
    }
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// Four nodes of RowsBody's column m: xi, s, s', s'' at p[0..3] into k, dk, ddk at q[0..2].
__attribute__((target("avx2,fma"))) inline void RowsGroup(double xw, double u, double d, double c,
                                                          const double* const* p,
                                                          double* const* q) {
  const __m256d w0 = _mm256_set1_pd(xw), um = _mm256_set1_pd(u), dm = _mm256_set1_pd(d);
  const __m256d cz = _mm256_set1_pd(c);
  const __m256d diff = _mm256_fmsub_pd(_mm256_loadu_pd(p[0]), w0, um);
  const __m256d ex =
      avx2::Avx2Exp(_mm256_mul_pd(_mm256_set1_pd(-0.5), _mm256_fmadd_pd(diff, diff, dm)));
  const __m256d em = _mm256_mul_pd(cz, ex);
  const __m256d gam = _mm256_mul_pd(_mm256_sub_pd(_mm256_setzero_pd(), diff), w0);
  const __m256d de = _mm256_mul_pd(em, gam);
  const __m256d dde = _mm256_mul_pd(em, _mm256_fmsub_pd(gam, gam, _mm256_mul_pd(w0, w0)));
  const __m256d sv = _mm256_loadu_pd(p[1]), s1 = _mm256_loadu_pd(p[2]);
  const __m256d s2 = _mm256_loadu_pd(p[3]);
  _mm256_storeu_pd(q[0], _mm256_mul_pd(sv, em));
  _mm256_storeu_pd(q[1], _mm256_fmadd_pd(s1, em, _mm256_mul_pd(sv, de)));
  const __m256d two_s1 = _mm256_add_pd(s1, s1);
  _mm256_storeu_pd(q[2],
                   _mm256_fmadd_pd(s2, em, _mm256_fmadd_pd(two_s1, de, _mm256_mul_pd(sv, dde))));
}

// RowsBody in AVX2 lanes: the exponent, exp (avx2_math.h, the Exp kernel's) and the
// derivatives of four nodes at a time; a short last group padded (every node takes the same path).
__attribute__((target("avx2,fma"))) void RowsAvx2(const RowsArgs& r) {
  for (int m = 0; m < r.inducing; ++m) {
    const long col = static_cast<long>(m) * r.ld;
    int g = 0;
    for (; g + 4 <= r.count; g += 4) {
      const double* p[4] = {r.xi + g, r.sv + g, r.sd1 + g, r.sd2 + g};
      double* q[3] = {r.k + col + g, r.dk + col + g, r.ddk + col + g};
      RowsGroup(r.w0, r.u0[m], r.dist[m], r.cz[m], p, q);
    }
    if (g < r.count) {  // the last nodes padded with the last one
      const int lanes = r.count - g;
      double in[4][4], out[3][4];
      for (int l = 0; l < 4; ++l) {
        const int at = g + std::min(l, lanes - 1);
        in[0][l] = r.xi[at];
        in[1][l] = r.sv[at];
        in[2][l] = r.sd1[at];
        in[3][l] = r.sd2[at];
      }
      const double* p[4] = {in[0], in[1], in[2], in[3]};
      double* q[3] = {out[0], out[1], out[2]};
      RowsGroup(r.w0, r.u0[m], r.dist[m], r.cz[m], p, q);
      for (int l = 0; l < lanes; ++l) {
        r.k[col + g + l] = out[0][l];
        r.dk[col + g + l] = out[1][l];
        r.ddk[col + g + l] = out[2][l];
      }
    }
  }
}
__attribute__((target("avx2,fma"))) void FeaturesAvx2(const FeaturesArgs& r) { FeaturesBody(r); }
#define ECOTRAJ_GP_AVX2 1
#endif

void Rows(const RowsArgs& r) {
#ifdef ECOTRAJ_GP_AVX2
  if (MatMulUsesAvx2()) return RowsAvx2(r);
#endif
  RowsBody(r);
}

void Features(const FeaturesArgs& r) {
#ifdef ECOTRAJ_GP_AVX2
  if (MatMulUsesAvx2()) return FeaturesAvx2(r);
#endif
  FeaturesBody(r);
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
    RowsArgs rows;
    rows.inducing = mm;
    rows.count = count;
    rows.ld = cap;
    rows.w0 = w0;
    rows.xi = xi;
    rows.u0 = j.u.col(0).data();
    rows.dist = w.dist.data();
    rows.cz = j.cz.data();
    rows.sv = sv;
    rows.sd1 = sd1;
    rows.sd2 = sd2;
    rows.k = w.k.data();
    rows.dk = w.dk.data();
    rows.ddk = w.ddk.data();
    Rows(rows);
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
      FeaturesArgs fa;
      fa.count = count;
      fa.features = features_;
      fa.s0 = s0;
      fa.s1 = s1;
      fa.first = first;
      fa.q0 = (s0 - 1) * features_;
      fa.ldo = ldo;
      fa.w0 = w0;
      fa.amplitude = j.amplitude;
      fa.xi = xi;
      fa.om0 = j.omega.col(0).data();
      fa.phase = w.task_phase.data();
      fa.om_xi = j.om_xi.data();
      fa.om_xi2 = j.om_xi2.data();
      fa.sv = sv;
      fa.sd1 = sd1;
      fa.sd2 = sd2;
      fa.theta = gw.theta.data();
      fa.sn = gw.sn.data();
      fa.cs = gw.cs.data();
      fa.out = gw.out.data();
      fa.dout = gw.dout.data();
      fa.ddout = gw.ddout.data();
      Features(fa);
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
