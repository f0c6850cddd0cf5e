// States side by side in GCC vector types, one per lane: the kernel is compiled twice from the
// same inlined body, four lanes for AVX2/FMA and two for the baseline. Contract: rnea_batch.h.
#include "ecotraj/dynamics/rnea_batch.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "ecotraj/dynamics/base/avx2_math.h"
#include "ecotraj/dynamics/rnea_impl.h"

#if defined(__x86_64__) && defined(__GNUC__)
#define ECOTRAJ_RNEA_BATCH_AVX2 1
#endif

namespace ecotraj::dynamics {
namespace {

typedef double V4 __attribute__((vector_size(32)));  // AVX2: four lanes
typedef double V2 __attribute__((vector_size(16)));  // baseline (SSE2): two
template <typename V>
constexpr int kLanes = static_cast<int>(sizeof(V) / sizeof(double));
constexpr int kMaxJoints = 16;  // larger chains take the fallback

#define ECOTRAJ_BATCH_INLINE inline __attribute__((always_inline))

using Joint = RneaBatch::Joint;

#ifdef ECOTRAJ_RNEA_BATCH_AVX2
// The AVX2 lanes' sin, cos and tanh (base/avx2_math.h), through memory: no vector crosses a call.
__attribute__((target("avx2,fma"))) inline void SinCos4(const double* x, double* s, double* c) {
  avx2::Avx2SinCos4(x, s, c);
}
__attribute__((target("avx2,fma"))) inline void Tanh4(double* x) {
  _mm256_storeu_pd(x, avx2::Avx2Tanh(_mm256_loadu_pd(x)));
}
#else
inline void SinCos4(const double* x, double* s, double* c) {
  for (int w = 0; w < 4; ++w) sincos(x[w], s + w, c + w);
}
inline void Tanh4(double* x) {
  for (int w = 0; w < 4; ++w) x[w] = std::tanh(x[w]);
}
#endif

// out = R^T m for a row-major R.
template <typename V>
ECOTRAJ_BATCH_INLINE void RotateTransposed(const double* r, const V* m, V* out) {
  for (int j = 0; j < 3; ++j) out[j] = r[j] * m[0] + r[3 + j] * m[1] + r[6 + j] * m[2];
}

// out = R m for a row-major R.
template <typename V>
ECOTRAJ_BATCH_INLINE void Rotate(const double* r, const V* m, V* out) {
  for (int j = 0; j < 3; ++j) out[j] = r[3 * j] * m[0] + r[3 * j + 1] * m[1] + r[3 * j + 2] * m[2];
}

template <typename V>
ECOTRAJ_BATCH_INLINE void Cross(const V* a, const V* b, V* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

// Motion transform parent -> joint frame i: e = Rot(axis, q)^T R0^T applied to [omega; v] as
// omega' = e omega, v' = e (v - r x omega).
template <typename V>
ECOTRAJ_BATCH_INLINE void TransformMotion(const Joint& j, const V& c, const V& s, const V* m,
                                          V* out) {
  V rw[3], lin[3], t[6];
  for (int x = 0; x < 3; ++x) rw[x] = V{} + j.r[x];
  Cross(rw, m, lin);
  for (int x = 0; x < 3; ++x) lin[x] = m[3 + x] - lin[x];
  RotateTransposed(j.rotation, m, t);
  RotateTransposed(j.rotation, lin, t + 3);
  for (int b = 0; b < 6; b += 3) {
    out[b + j.k] = t[b + j.k];
    out[b + j.k1] = c * t[b + j.k1] + s * t[b + j.k2];
    out[b + j.k2] = c * t[b + j.k2] - s * t[b + j.k1];
  }
}

// e^T y = R0 Rot(axis, q) y for a 3-vector y.
template <typename V>
ECOTRAJ_BATCH_INLINE void TransformBack(const Joint& j, const V& c, const V& s, const V* y,
                                        V* out) {
  V z[3];
  z[j.k] = y[j.k];
  z[j.k1] = c * y[j.k1] - s * y[j.k2];
  z[j.k2] = s * y[j.k1] + c * y[j.k2];
  Rotate(j.rotation, z, out);
}

// The local inertia times a motion: [I_O omega + h x v; m v - h x omega].
template <typename V>
ECOTRAJ_BATCH_INLINE void ApplyInertia(const Joint& j, const V* m, V* out) {
  V h[3] = {V{} + j.h[0], V{} + j.h[1], V{} + j.h[2]}, hv[3], hw[3];
  Cross(h, m + 3, hv);
  Cross(h, m, hw);
  RotateTransposed(j.inertia, m, out);  // I_O is symmetric
  for (int x = 0; x < 3; ++x) {
    out[x] += hv[x];
    out[3 + x] = j.mass * m[3 + x] - hw[x];
  }
}

// One pass over kLanes states: sn, cn = sin q, cos q, th = tanh(v / eps) (joints with Coulomb
// friction), v, a (nullptr: zero) and the outputs hold joint i's lanes at [i]; f and cs are
// scratch (6 n and 2 n vectors).
template <typename V>
ECOTRAJ_BATCH_INLINE void Pass(const Joint* joints, int n, const double* gravity, const V* sn,
                               const V* cn, const V* th, const V* v, const V* a, V* tau,
                               V* tau_friction, V* f, V* cs) {
  const V zero = {};
  V vp[6], ap[6];
  for (int x = 0; x < 6; ++x) vp[x] = zero;
  for (int x = 0; x < 3; ++x) {
    ap[x] = zero;
    ap[3 + x] = zero - gravity[x];
  }
  for (int i = 0; i < n; ++i) {
    const Joint& j = joints[i];
    const V c = cn[i], s = j.sign * sn[i];
    V vi[6], ai[6];
    TransformMotion(j, c, s, vp, vi);
    TransformMotion(j, c, s, ap, ai);
    const V sv = j.sign * v[i];
    vi[j.k] += sv;
    ai[j.k1] += vi[j.k2] * sv;
    ai[j.k2] -= vi[j.k1] * sv;
    ai[3 + j.k1] += vi[3 + j.k2] * sv;
    ai[3 + j.k2] -= vi[3 + j.k1] * sv;
    if (a) ai[j.k] += j.sign * a[i];
    // f = I a + v x* (I v), v x* p = [omega x p_n + v x p_f; omega x p_f].
    V ia[6], iv[6], c1[3], c2[3], c3[3];
    ApplyInertia(j, ai, ia);
    ApplyInertia(j, vi, iv);
    Cross(vi, iv, c1);
    Cross(vi + 3, iv + 3, c2);
    Cross(vi, iv + 3, c3);
    V* fi = f + 6 * i;
    for (int x = 0; x < 3; ++x) {
      fi[x] = ia[x] + c1[x] + c2[x];
      fi[3 + x] = ia[3 + x] + c3[x];
    }
    cs[2 * i] = c;
    cs[2 * i + 1] = s;
    for (int x = 0; x < 6; ++x) {
      vp[x] = vi[x];
      ap[x] = ai[x];
    }
  }
  for (int i = n - 1; i >= 0; --i) {
    const Joint& j = joints[i];
    const V* fi = f + 6 * i;
    V t = j.sign * fi[j.k];
    if (a) t += j.reflected * a[i];
    V friction = j.viscous * v[i];
    if (j.coulomb != 0.0) friction += j.coulomb * th[i];
    tau[i] = t + friction;
    tau_friction[i] = friction;
    if (i > 0) {
      // Force transform i -> parent: f = e^T f', n = e^T n' + r x f.
      V lin[3], ang[3], rw[3], rf[3];
      TransformBack(j, cs[2 * i], cs[2 * i + 1], fi + 3, lin);
      TransformBack(j, cs[2 * i], cs[2 * i + 1], fi, ang);
      for (int x = 0; x < 3; ++x) rw[x] = j.r[x] + zero;
      Cross(rw, lin, rf);
      V* fp = f + 6 * (i - 1);
      for (int x = 0; x < 3; ++x) {
        fp[x] += ang[x] + rf[x];
        fp[3 + x] += lin[x];
      }
    }
  }
}

template <typename V>
ECOTRAJ_BATCH_INLINE void Loop(const Joint* joints, int n, const double* gravity, int count,
                               const double* q, const double* v, const double* a, int ld,
                               double* tau, double* tau_friction, int ld_out) {
  V qb[kMaxJoints], vb[kMaxJoints], ab[kMaxJoints], tb[kMaxJoints], fb[kMaxJoints];
  V sn[kMaxJoints], cn[kMaxJoints], th[kMaxJoints] = {};
  V f[6 * kMaxJoints], cs[2 * kMaxJoints];
  for (int g0 = 0; g0 < count; g0 += kLanes<V>) {
    // A short last pass repeats its last state in the spare lanes.
    for (int w = 0; w < kLanes<V>; ++w) {
      const long col = static_cast<long>(g0 + w < count ? g0 + w : count - 1) * ld;
      for (int i = 0; i < n; ++i) {
        qb[i][w] = q[col + i];
        vb[i][w] = v[col + i];
        ab[i][w] = a ? a[col + i] : 0.0;
      }
    }
    if constexpr (kLanes<V> == 4) {
      for (int i = 0; i < n; ++i) {
        SinCos4(reinterpret_cast<const double*>(&qb[i]), reinterpret_cast<double*>(&sn[i]),
                reinterpret_cast<double*>(&cn[i]));
        if (joints[i].coulomb != 0.0) {
          th[i] = vb[i] / joints[i].smoothing;
          Tanh4(reinterpret_cast<double*>(&th[i]));
        }
      }
    } else {
      for (int i = 0; i < n; ++i) {
        for (int w = 0; w < kLanes<V>; ++w) {
          double sw, cw;
          sincos(qb[i][w], &sw, &cw);
          sn[i][w] = sw;
          cn[i][w] = cw;
          if (joints[i].coulomb != 0.0) th[i][w] = std::tanh(vb[i][w] / joints[i].smoothing);
        }
      }
    }
    Pass(joints, n, gravity, sn, cn, th, vb, a ? ab : nullptr, tb, fb, f, cs);
    for (int w = 0; w < kLanes<V> && g0 + w < count; ++w) {
      const long col = static_cast<long>(g0 + w) * ld_out;
      for (int i = 0; i < n; ++i) tau[col + i] = tb[i][w];
      if (tau_friction) {
        for (int i = 0; i < n; ++i) tau_friction[col + i] = fb[i][w];
      }
    }
  }
}

using Kernel = void (*)(const Joint*, int, const double*, int, const double*, const double*,
                        const double*, int, double*, double*, int);

#ifdef ECOTRAJ_RNEA_BATCH_AVX2
__attribute__((target("avx2,fma"))) void LoopAvx2(const Joint* joints, int n, const double* gravity,
                                                  int count, const double* q, const double* v,
                                                  const double* a, int ld, double* tau,
                                                  double* tau_friction, int ld_out) {
  Loop<V4>(joints, n, gravity, count, q, v, a, ld, tau, tau_friction, ld_out);
}
#endif

void LoopBaseline(const Joint* joints, int n, const double* gravity, int count, const double* q,
                  const double* v, const double* a, int ld, double* tau, double* tau_friction,
                  int ld_out) {
  Loop<V2>(joints, n, gravity, count, q, v, a, ld, tau, tau_friction, ld_out);
}

Kernel ChooseKernel() {
#ifdef ECOTRAJ_RNEA_BATCH_AVX2
  // The same switch as the planner's kernels (learning/matmul.h).
  if (std::getenv("ECOTRAJ_NO_AVX2") == nullptr) {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return LoopAvx2;
  }
#endif
  return LoopBaseline;
}

}  // namespace

RneaBatch::RneaBatch(const Model& model) : model_(&model) {
  const int n = model.nv();
  const Data data(model);  // its coordinate-axis detection and local inertias
  vectorized_ = n <= kMaxJoints;
  joints_.resize(n);
  for (int i = 0; i < n; ++i) {
    Joint& j = joints_[i];
    if (data.axis_index[i] < 0) vectorized_ = false;
    j.k = std::max(0, data.axis_index[i]);
    j.k1 = (j.k + 1) % 3;
    j.k2 = (j.k + 2) % 3;
    j.sign = data.axis_sign[i];
    const Eigen::Isometry3d& x = model.joint_placement[i];
    for (int r = 0; r < 3; ++r) {
      j.r[r] = x.translation()(r);
      j.h[r] = data.local_inertia[i].h(r);
      for (int col = 0; col < 3; ++col) {
        j.rotation[3 * r + col] = x.linear()(r, col);
        j.inertia[3 * r + col] = data.local_inertia[i].rotational(r, col);
      }
    }
    j.mass = data.local_inertia[i].mass;
    const Actuator& act = model.actuators[i];
    j.viscous = act.viscous_friction;
    j.coulomb = act.coulomb_friction;
    j.smoothing = act.coulomb_friction != 0.0 ? act.coulomb_smoothing : 1.0;
    j.reflected = act.reflected_inertia;
  }
  for (int r = 0; r < 3; ++r) gravity_[r] = model.gravity(r);
}

void RneaBatch::Compute(int count, const double* q, const double* v, const double* a, int ld,
                        double* tau, double* tau_friction, int ld_out, Data* data) const noexcept {
  if (count <= 0) return;
  const int n = model_->nv();
  if (vectorized_) {
    static const Kernel kernel = ChooseKernel();
    kernel(joints_.data(), n, gravity_, count, q, v, a, ld, tau, tau_friction, ld_out);
    return;
  }
  using Map = Eigen::Map<const Eigen::VectorXd>;
  for (int g = 0; g < count; ++g) {
    const long in = static_cast<long>(g) * ld, out = static_cast<long>(g) * ld_out;
    if (a) {
      const Eigen::Map<const Eigen::VectorXd> acc(a + in, n);
      const Eigen::Ref<const Eigen::VectorXd> acc_ref(acc);
      internal::RneaLocal<double>(*model_, *data, Map(q + in, n), Map(v + in, n), &acc_ref);
    } else {
      internal::RneaLocal<double>(*model_, *data, Map(q + in, n), Map(v + in, n), nullptr);
    }
    for (int i = 0; i < n; ++i) tau[out + i] = data->tau(i);
    if (tau_friction) {
      for (int i = 0; i < n; ++i) tau_friction[out + i] = data->tau_friction(i);
    }
  }
}

}  // namespace ecotraj::dynamics
