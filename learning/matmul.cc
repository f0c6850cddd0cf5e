#include "ecotraj/learning/matmul.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "ecotraj/dynamics/base/avx2_math.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define ECOTRAJ_HAVE_AVX2_KERNEL 1
#endif

namespace ecotraj::learning {
namespace {

void EigenMatMul(const double* a, int lda, const double* b, int ldb, double* c, int ldc, int m,
                 int k, int n) {
  using Stride = Eigen::OuterStride<>;
  const Eigen::Map<const Eigen::MatrixXd, 0, Stride> ma(a, m, k, Stride(lda));
  const Eigen::Map<const Eigen::MatrixXd, 0, Stride> mb(b, k, n, Stride(ldb));
  Eigen::Map<Eigen::MatrixXd, 0, Stride> mc(c, m, n, Stride(ldc));
  mc.noalias() = ma * mb;
}

template <typename T>
void EigenMatMulT(const T* a, int lda, const T* b, int ldb, T* c, int ldc, int m, int k, int n) {
  using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  using Stride = Eigen::OuterStride<>;
  const Eigen::Map<const Matrix, 0, Stride> ma(a, m, k, Stride(lda));
  const Eigen::Map<const Matrix, 0, Stride> mb(b, k, n, Stride(ldb));
  Eigen::Map<Matrix, 0, Stride> mc(c, m, n, Stride(ldc));
  mc.noalias() = ma * mb;
}

template <typename T>
void ScalarTanhLayer(T* z, T* dz, T* ddz, long begin, long end) {
  for (long i = begin; i < end; ++i) {
    const T h = std::tanh(z[i]), g = T(1) - h * h;
    ddz[i] = g * ddz[i] - T(2) * h * g * dz[i] * dz[i];
    dz[i] = g * dz[i];
    z[i] = h;
  }
}

template <typename T>
void EigenTanhLayer(T* z, T* dz, T* ddz, long size) {
  using Array = Eigen::Array<T, Eigen::Dynamic, 1>;
  Eigen::Map<Array> h(z, size), d(dz, size), dd(ddz, size);
  h = T(1) - T(2) / ((T(2) * h).exp() + T(1));
  dd = (T(1) - h.square()) * dd - T(2) * h * (T(1) - h.square()) * d.square();
  d = (T(1) - h.square()) * d;
}

template <typename T>
void EigenTanh(T* z, long size) {
  Eigen::Map<Eigen::Array<T, Eigen::Dynamic, 1>> h(z, size);
  h = T(1) - T(2) / ((T(2) * h).exp() + T(1));
}

#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
using avx2::Avx2Exp;
using avx2::Avx2SinCos4;
using avx2::Avx2Tanh;

__attribute__((target("avx2,fma"))) void Avx2TanhLayer(double* z, double* dz, double* ddz,
                                                       long size) {
  const __m256d one = _mm256_set1_pd(1.0), two = _mm256_set1_pd(2.0);
  long i = 0;
  for (; i + 4 <= size; i += 4) {
    const __m256d h = Avx2Tanh(_mm256_loadu_pd(z + i));
    const __m256d g = _mm256_fnmadd_pd(h, h, one);  // 1 - h^2
    const __m256d d = _mm256_loadu_pd(dz + i);
    const __m256d dd = _mm256_loadu_pd(ddz + i);
    // ddh = g ddz - 2 h g dz^2
    const __m256d hg2 = _mm256_mul_pd(_mm256_mul_pd(two, h), g);
    _mm256_storeu_pd(ddz + i, _mm256_fnmadd_pd(_mm256_mul_pd(hg2, d), d, _mm256_mul_pd(g, dd)));
    _mm256_storeu_pd(dz + i, _mm256_mul_pd(g, d));
    _mm256_storeu_pd(z + i, h);
  }
  ScalarTanhLayer(z, dz, ddz, i, size);
}

// Avx2TanhLayer's values alone (its tail through std::tanh too).
__attribute__((target("avx2,fma"))) void Avx2TanhValues(double* z, long size) {
  long i = 0;
  for (; i + 4 <= size; i += 4) _mm256_storeu_pd(z + i, Avx2Tanh(_mm256_loadu_pd(z + i)));
  for (; i < size; ++i) z[i] = std::tanh(z[i]);
}

__attribute__((target("avx2,fma"))) void Avx2Exp(double* x, long size) {
  long i = 0;
  for (; i + 4 <= size; i += 4) _mm256_storeu_pd(x + i, Avx2Exp(_mm256_loadu_pd(x + i)));
  if (i < size) {  // the last size % 4 entries through the same vector code, padded
    double pad[4] = {0.0, 0.0, 0.0, 0.0};
    std::copy(x + i, x + size, pad);
    _mm256_storeu_pd(pad, Avx2Exp(_mm256_loadu_pd(pad)));
    std::copy(pad, pad + (size - i), x + i);
  }
}

__attribute__((target("avx2,fma"))) void Avx2SinCos(const double* x, double* sn, double* cs,
                                                    long size) {
  long i = 0;
  for (; i + 4 <= size; i += 4) Avx2SinCos4(x + i, sn + i, cs + i);
  if (i < size) {  // the last size % 4 entries through the same vector code, padded
    double pad[4] = {0.0, 0.0, 0.0, 0.0}, pad_sn[4], pad_cs[4];
    std::copy(x + i, x + size, pad);
    Avx2SinCos4(pad, pad_sn, pad_cs);
    std::copy(pad_sn, pad_sn + (size - i), sn + i);
    std::copy(pad_cs, pad_cs + (size - i), cs + i);
  }
}

// Blocks of 8 rows x 4 columns of C in eight 4-wide accumulators, then blocks of 4 rows, then
// the last m % 4 rows by masked loads and stores (a 50-row layer or a 6-row output stays
// vectorised); columns left over one at a time.
__attribute__((target("avx2,fma"))) void Avx2MatMul(const double* a, int lda, const double* b,
                                                    int ldb, double* c, int ldc, int m, int k,
                                                    int n) {
  const int tail = m % 4;
  alignas(32) long long mask_bits[4];
  for (int r = 0; r < 4; ++r) mask_bits[r] = r < tail ? -1 : 0;
  const __m256i mask = _mm256_load_si256(reinterpret_cast<const __m256i*>(mask_bits));
  const int m4 = m - tail;
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const double* b0 = b + static_cast<long>(j) * ldb;
    const double* b1 = b0 + ldb;
    const double* b2 = b1 + ldb;
    const double* b3 = b2 + ldb;
    double* cj = c + static_cast<long>(j) * ldc;
    int i = 0;
    for (; i + 8 <= m4; i += 8) {
      __m256d c00 = _mm256_setzero_pd(), c01 = c00, c02 = c00, c03 = c00;
      __m256d c10 = c00, c11 = c00, c12 = c00, c13 = c00;
      for (int p = 0; p < k; ++p) {
        const double* ap = a + static_cast<long>(p) * lda + i;
        const __m256d a0 = _mm256_loadu_pd(ap), a1 = _mm256_loadu_pd(ap + 4);
        __m256d w = _mm256_broadcast_sd(b0 + p);
        c00 = _mm256_fmadd_pd(a0, w, c00);
        c10 = _mm256_fmadd_pd(a1, w, c10);
        w = _mm256_broadcast_sd(b1 + p);
        c01 = _mm256_fmadd_pd(a0, w, c01);
        c11 = _mm256_fmadd_pd(a1, w, c11);
        w = _mm256_broadcast_sd(b2 + p);
        c02 = _mm256_fmadd_pd(a0, w, c02);
        c12 = _mm256_fmadd_pd(a1, w, c12);
        w = _mm256_broadcast_sd(b3 + p);
        c03 = _mm256_fmadd_pd(a0, w, c03);
        c13 = _mm256_fmadd_pd(a1, w, c13);
      }
      _mm256_storeu_pd(cj + i, c00);
      _mm256_storeu_pd(cj + i + 4, c10);
      _mm256_storeu_pd(cj + ldc + i, c01);
      _mm256_storeu_pd(cj + ldc + i + 4, c11);
      _mm256_storeu_pd(cj + 2 * ldc + i, c02);
      _mm256_storeu_pd(cj + 2 * ldc + i + 4, c12);
      _mm256_storeu_pd(cj + 3 * ldc + i, c03);
      _mm256_storeu_pd(cj + 3 * ldc + i + 4, c13);
    }
    for (; i < m; i += 4) {
      const bool masked = i >= m4;
      __m256d c0 = _mm256_setzero_pd(), c1 = c0, c2 = c0, c3 = c0;
      for (int p = 0; p < k; ++p) {
        const double* ap = a + static_cast<long>(p) * lda + i;
        const __m256d a0 = masked ? _mm256_maskload_pd(ap, mask) : _mm256_loadu_pd(ap);
        c0 = _mm256_fmadd_pd(a0, _mm256_broadcast_sd(b0 + p), c0);
        c1 = _mm256_fmadd_pd(a0, _mm256_broadcast_sd(b1 + p), c1);
        c2 = _mm256_fmadd_pd(a0, _mm256_broadcast_sd(b2 + p), c2);
        c3 = _mm256_fmadd_pd(a0, _mm256_broadcast_sd(b3 + p), c3);
      }
      if (masked) {
        _mm256_maskstore_pd(cj + i, mask, c0);
        _mm256_maskstore_pd(cj + ldc + i, mask, c1);
        _mm256_maskstore_pd(cj + 2 * ldc + i, mask, c2);
        _mm256_maskstore_pd(cj + 3 * ldc + i, mask, c3);
      } else {
        _mm256_storeu_pd(cj + i, c0);
        _mm256_storeu_pd(cj + ldc + i, c1);
        _mm256_storeu_pd(cj + 2 * ldc + i, c2);
        _mm256_storeu_pd(cj + 3 * ldc + i, c3);
      }
    }
  }
  for (; j < n; ++j) {
    const double* bj = b + static_cast<long>(j) * ldb;
    double* cj = c + static_cast<long>(j) * ldc;
    for (int i = 0; i < m; i += 4) {
      const bool masked = i >= m4;
      __m256d s = _mm256_setzero_pd();
      for (int p = 0; p < k; ++p) {
        const double* ap = a + static_cast<long>(p) * lda + i;
        const __m256d a0 = masked ? _mm256_maskload_pd(ap, mask) : _mm256_loadu_pd(ap);
        s = _mm256_fmadd_pd(a0, _mm256_broadcast_sd(bj + p), s);
      }
      if (masked) {
        _mm256_maskstore_pd(cj + i, mask, s);
      } else {
        _mm256_storeu_pd(cj + i, s);
      }
    }
  }
}

// tanh of 8 floats as Avx2Tanh: exp(r) by its Taylor polynomial of degree 7 (truncation below
// 1e-8 relative), |x| capped at 10 (tanh = 1 in float).
__attribute__((target("avx2,fma"))) inline __m256 Avx2TanhF(__m256 x) {
  const __m256 sign_mask = _mm256_set1_ps(-0.0f);
  const __m256 sign = _mm256_and_ps(x, sign_mask);
  const __m256 ax = _mm256_min_ps(_mm256_andnot_ps(sign_mask, x), _mm256_set1_ps(10.0f));
  const __m256 y = _mm256_mul_ps(ax, _mm256_set1_ps(-2.0f));
  const __m256 k = _mm256_round_ps(_mm256_mul_ps(y, _mm256_set1_ps(1.44269504f)),
                                   _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256 r = _mm256_fnmadd_ps(k, _mm256_set1_ps(0.693145752f), y);  // ln 2 in two parts
  r = _mm256_fnmadd_ps(k, _mm256_set1_ps(1.42860677e-6f), r);
  static constexpr float kInvFactorialF[8] = {1.0f,      1.0f,       1.0f / 2,   1.0f / 6,
                                              1.0f / 24, 1.0f / 120, 1.0f / 720, 1.0f / 5040};
  __m256 p = _mm256_set1_ps(kInvFactorialF[7]);
  for (int n = 6; n >= 0; --n) p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(kInvFactorialF[n]));
  // 2^k from the exponent bits (k in [-29, 0]).
  const __m256i ki = _mm256_cvtps_epi32(k);
  const __m256 two_k =
      _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(ki, _mm256_set1_epi32(127)), 23));
  const __m256 e = _mm256_mul_ps(p, two_k);
  const __m256 one = _mm256_set1_ps(1.0f);
  const __m256 t = _mm256_div_ps(_mm256_sub_ps(one, e), _mm256_add_ps(one, e));
  return _mm256_or_ps(t, sign);
}

__attribute__((target("avx2,fma"))) void Avx2TanhLayerF(float* z, float* dz, float* ddz,
                                                        long size) {
  const __m256 one = _mm256_set1_ps(1.0f), two = _mm256_set1_ps(2.0f);
  long i = 0;
  for (; i + 8 <= size; i += 8) {
    const __m256 h = Avx2TanhF(_mm256_loadu_ps(z + i));
    const __m256 g = _mm256_fnmadd_ps(h, h, one);
    const __m256 d = _mm256_loadu_ps(dz + i);
    const __m256 dd = _mm256_loadu_ps(ddz + i);
    const __m256 hg2 = _mm256_mul_ps(_mm256_mul_ps(two, h), g);
    _mm256_storeu_ps(ddz + i, _mm256_fnmadd_ps(_mm256_mul_ps(hg2, d), d, _mm256_mul_ps(g, dd)));
    _mm256_storeu_ps(dz + i, _mm256_mul_ps(g, d));
    _mm256_storeu_ps(z + i, h);
  }
  ScalarTanhLayer(z, dz, ddz, i, size);
}

// Single precision: blocks of 16 rows x 4 columns of C in eight 8-wide accumulators, then
// blocks of 8 rows, then the last m % 8 rows by masked loads and stores (so a 100-row layer
// or a 6-row output stays vectorised); columns left over one at a time.
__attribute__((target("avx2,fma"))) void Avx2MatMulF(const float* a, int lda, const float* b,
                                                     int ldb, float* c, int ldc, int m, int k,
                                                     int n) {
  const int tail = m % 8;
  alignas(32) int mask_bits[8];
  for (int r = 0; r < 8; ++r) mask_bits[r] = r < tail ? -1 : 0;
  const __m256i mask = _mm256_load_si256(reinterpret_cast<const __m256i*>(mask_bits));
  const int m8 = m - tail;
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const float* b0 = b + static_cast<long>(j) * ldb;
    const float* b1 = b0 + ldb;
    const float* b2 = b1 + ldb;
    const float* b3 = b2 + ldb;
    float* cj = c + static_cast<long>(j) * ldc;
    int i = 0;
    for (; i + 16 <= m8; i += 16) {
      __m256 c00 = _mm256_setzero_ps(), c01 = c00, c02 = c00, c03 = c00;
      __m256 c10 = c00, c11 = c00, c12 = c00, c13 = c00;
      for (int p = 0; p < k; ++p) {
        const float* ap = a + static_cast<long>(p) * lda + i;
        const __m256 a0 = _mm256_loadu_ps(ap), a1 = _mm256_loadu_ps(ap + 8);
        __m256 w = _mm256_broadcast_ss(b0 + p);
        c00 = _mm256_fmadd_ps(a0, w, c00);
        c10 = _mm256_fmadd_ps(a1, w, c10);
        w = _mm256_broadcast_ss(b1 + p);
        c01 = _mm256_fmadd_ps(a0, w, c01);
        c11 = _mm256_fmadd_ps(a1, w, c11);
        w = _mm256_broadcast_ss(b2 + p);
        c02 = _mm256_fmadd_ps(a0, w, c02);
        c12 = _mm256_fmadd_ps(a1, w, c12);
        w = _mm256_broadcast_ss(b3 + p);
        c03 = _mm256_fmadd_ps(a0, w, c03);
        c13 = _mm256_fmadd_ps(a1, w, c13);
      }
      _mm256_storeu_ps(cj + i, c00);
      _mm256_storeu_ps(cj + i + 8, c10);
      _mm256_storeu_ps(cj + ldc + i, c01);
      _mm256_storeu_ps(cj + ldc + i + 8, c11);
      _mm256_storeu_ps(cj + 2 * ldc + i, c02);
      _mm256_storeu_ps(cj + 2 * ldc + i + 8, c12);
      _mm256_storeu_ps(cj + 3 * ldc + i, c03);
      _mm256_storeu_ps(cj + 3 * ldc + i + 8, c13);
    }
    for (; i < m; i += 8) {
      const bool masked = i >= m8;
      __m256 c0 = _mm256_setzero_ps(), c1 = c0, c2 = c0, c3 = c0;
      for (int p = 0; p < k; ++p) {
        const float* ap = a + static_cast<long>(p) * lda + i;
        const __m256 a0 = masked ? _mm256_maskload_ps(ap, mask) : _mm256_loadu_ps(ap);
        c0 = _mm256_fmadd_ps(a0, _mm256_broadcast_ss(b0 + p), c0);
        c1 = _mm256_fmadd_ps(a0, _mm256_broadcast_ss(b1 + p), c1);
        c2 = _mm256_fmadd_ps(a0, _mm256_broadcast_ss(b2 + p), c2);
        c3 = _mm256_fmadd_ps(a0, _mm256_broadcast_ss(b3 + p), c3);
      }
      if (masked) {
        _mm256_maskstore_ps(cj + i, mask, c0);
        _mm256_maskstore_ps(cj + ldc + i, mask, c1);
        _mm256_maskstore_ps(cj + 2 * ldc + i, mask, c2);
        _mm256_maskstore_ps(cj + 3 * ldc + i, mask, c3);
      } else {
        _mm256_storeu_ps(cj + i, c0);
        _mm256_storeu_ps(cj + ldc + i, c1);
        _mm256_storeu_ps(cj + 2 * ldc + i, c2);
        _mm256_storeu_ps(cj + 3 * ldc + i, c3);
      }
    }
  }
  for (; j < n; ++j) {
    const float* bj = b + static_cast<long>(j) * ldb;
    float* cj = c + static_cast<long>(j) * ldc;
    for (int i = 0; i < m; i += 8) {
      const bool masked = i >= m8;
      __m256 s = _mm256_setzero_ps();
      for (int p = 0; p < k; ++p) {
        const float* ap = a + static_cast<long>(p) * lda + i;
        const __m256 a0 = masked ? _mm256_maskload_ps(ap, mask) : _mm256_loadu_ps(ap);
        s = _mm256_fmadd_ps(a0, _mm256_broadcast_ss(bj + p), s);
      }
      if (masked) {
        _mm256_maskstore_ps(cj + i, mask, s);
      } else {
        _mm256_storeu_ps(cj + i, s);
      }
    }
  }
}

bool DetectAvx2() {
  if (std::getenv("ECOTRAJ_NO_AVX2") != nullptr) return false;
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#endif

}  // namespace

bool MatMulUsesAvx2() {
#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
  static const bool avx2 = DetectAvx2();
  return avx2;
#else
  return false;
#endif
}

void TanhLayer(double* z, double* dz, double* ddz, long size) {
#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
  if (MatMulUsesAvx2()) {
    Avx2TanhLayer(z, dz, ddz, size);
    return;
  }
#endif
  EigenTanhLayer(z, dz, ddz, size);
}

void Tanh(double* z, long size) {
#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
  if (MatMulUsesAvx2()) {
    Avx2TanhValues(z, size);
    return;
  }
#endif
  EigenTanh(z, size);
}

void Exp(double* x, long size) {
#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
  if (MatMulUsesAvx2()) {
    Avx2Exp(x, size);
    return;
  }
#endif
  for (long i = 0; i < size; ++i) x[i] = x[i] < -700.0 ? 0.0 : std::exp(std::min(x[i], 700.0));
}

void SinCos(const double* x, double* sin, double* cos, long size) {
#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
  if (MatMulUsesAvx2()) {
    Avx2SinCos(x, sin, cos, size);
    return;
  }
#endif
  for (long i = 0; i < size; ++i) ::sincos(x[i], sin + i, cos + i);
}

void TanhLayer(float* z, float* dz, float* ddz, long size) {
#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
  if (MatMulUsesAvx2()) {
    Avx2TanhLayerF(z, dz, ddz, size);
    return;
  }
#endif
  EigenTanhLayer(z, dz, ddz, size);
}

void MatMul(const float* a, int lda, const float* b, int ldb, float* c, int ldc, int m, int k,
            int n) {
#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
  if (MatMulUsesAvx2()) {
    Avx2MatMulF(a, lda, b, ldb, c, ldc, m, k, n);
    return;
  }
#endif
  EigenMatMulT(a, lda, b, ldb, c, ldc, m, k, n);
}

void MatMul(const double* a, int lda, const double* b, int ldb, double* c, int ldc, int m, int k,
            int n) {
#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
  if (MatMulUsesAvx2()) {
    Avx2MatMul(a, lda, b, ldb, c, ldc, m, k, n);
    return;
  }
#endif
  EigenMatMul(a, lda, b, ldb, c, ldc, m, k, n);
}

}  // namespace ecotraj::learning
