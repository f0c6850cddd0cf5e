#include "ecotraj/learning/matmul.h"

#include <Eigen/Core>
#include <cmath>
#include <cstdlib>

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

void ScalarTanhLayer(double* z, double* dz, double* ddz, long begin, long end) {
  for (long i = begin; i < end; ++i) {
    const double h = std::tanh(z[i]), g = 1.0 - h * h;
    ddz[i] = g * ddz[i] - 2.0 * h * g * dz[i] * dz[i];
    dz[i] = g * dz[i];
    z[i] = h;
  }
}

void EigenTanhLayer(double* z, double* dz, double* ddz, long size) {
  Eigen::Map<Eigen::ArrayXd> h(z, size), d(dz, size), dd(ddz, size);
  h = 1.0 - 2.0 / ((2.0 * h).exp() + 1.0);
  dd = (1.0 - h.square()) * dd - 2.0 * h * (1.0 - h.square()) * d.square();
  d = (1.0 - h.square()) * d;
}

#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
// tanh of 4 doubles: (1 - e) / (1 + e) with e = exp(-2|x|) = 2^k exp(r), k = round(y / ln 2),
// r = y - k ln 2 in [-ln2 / 2, ln2 / 2] (ln 2 in two parts), exp(r) by its Taylor polynomial of
// degree 13 (truncation below 1e-17), the sign of x put back at the end. |x| is capped at 20,
// where tanh is 1 to double precision.
__attribute__((target("avx2,fma"))) inline __m256d Avx2Tanh(__m256d x) {
  const __m256d sign_mask = _mm256_set1_pd(-0.0);
  const __m256d sign = _mm256_and_pd(x, sign_mask);
  const __m256d ax = _mm256_min_pd(_mm256_andnot_pd(sign_mask, x), _mm256_set1_pd(20.0));
  const __m256d y = _mm256_mul_pd(ax, _mm256_set1_pd(-2.0));
  const __m256d k = _mm256_round_pd(_mm256_mul_pd(y, _mm256_set1_pd(1.4426950408889634)),
                                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256d r = _mm256_fnmadd_pd(k, _mm256_set1_pd(6.93147180369123816490e-01), y);
  r = _mm256_fnmadd_pd(k, _mm256_set1_pd(1.90821492927058770002e-10), r);
  // Horner on 1/n!, n = 13 .. 0.
  static constexpr double kInvFactorial[14] = {1.0,
                                               1.0,
                                               1.0 / 2,
                                               1.0 / 6,
                                               1.0 / 24,
                                               1.0 / 120,
                                               1.0 / 720,
                                               1.0 / 5040,
                                               1.0 / 40320,
                                               1.0 / 362880,
                                               1.0 / 3628800,
                                               1.0 / 39916800,
                                               1.0 / 479001600,
                                               1.0 / 6227020800.0};
  __m256d p = _mm256_set1_pd(kInvFactorial[13]);
  for (int n = 12; n >= 0; --n) p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(kInvFactorial[n]));
  // 2^k from the exponent bits (k in [-58, 0]).
  const __m256i ki = _mm256_cvtepi32_epi64(_mm256_cvtpd_epi32(k));
  const __m256d two_k =
      _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_add_epi64(ki, _mm256_set1_epi64x(1023)), 52));
  const __m256d e = _mm256_mul_pd(p, two_k);
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d t = _mm256_div_pd(_mm256_sub_pd(one, e), _mm256_add_pd(one, e));
  return _mm256_or_pd(t, sign);
}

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

// Blocks of 8 rows x 4 columns of C in eight 4-wide accumulators; rows left over in a 4-row
// block and then one at a time, columns left over one at a time.
__attribute__((target("avx2,fma"))) void Avx2MatMul(const double* a, int lda, const double* b,
                                                    int ldb, double* c, int ldc, int m, int k,
                                                    int n) {
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const double* b0 = b + static_cast<long>(j) * ldb;
    const double* b1 = b0 + ldb;
    const double* b2 = b1 + ldb;
    const double* b3 = b2 + ldb;
    int i = 0;
    for (; i + 8 <= m; i += 8) {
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
      double* cj = c + static_cast<long>(j) * ldc + i;
      _mm256_storeu_pd(cj, c00);
      _mm256_storeu_pd(cj + 4, c10);
      _mm256_storeu_pd(cj + ldc, c01);
      _mm256_storeu_pd(cj + ldc + 4, c11);
      _mm256_storeu_pd(cj + 2 * ldc, c02);
      _mm256_storeu_pd(cj + 2 * ldc + 4, c12);
      _mm256_storeu_pd(cj + 3 * ldc, c03);
      _mm256_storeu_pd(cj + 3 * ldc + 4, c13);
    }
    for (; i + 4 <= m; i += 4) {
      __m256d c0 = _mm256_setzero_pd(), c1 = c0, c2 = c0, c3 = c0;
      for (int p = 0; p < k; ++p) {
        const __m256d a0 = _mm256_loadu_pd(a + static_cast<long>(p) * lda + i);
        c0 = _mm256_fmadd_pd(a0, _mm256_broadcast_sd(b0 + p), c0);
        c1 = _mm256_fmadd_pd(a0, _mm256_broadcast_sd(b1 + p), c1);
        c2 = _mm256_fmadd_pd(a0, _mm256_broadcast_sd(b2 + p), c2);
        c3 = _mm256_fmadd_pd(a0, _mm256_broadcast_sd(b3 + p), c3);
      }
      double* cj = c + static_cast<long>(j) * ldc + i;
      _mm256_storeu_pd(cj, c0);
      _mm256_storeu_pd(cj + ldc, c1);
      _mm256_storeu_pd(cj + 2 * ldc, c2);
      _mm256_storeu_pd(cj + 3 * ldc, c3);
    }
    for (; i < m; ++i) {
      double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
      for (int p = 0; p < k; ++p) {
        const double ap = a[static_cast<long>(p) * lda + i];
        s0 += ap * b0[p];
        s1 += ap * b1[p];
        s2 += ap * b2[p];
        s3 += ap * b3[p];
      }
      double* cj = c + static_cast<long>(j) * ldc + i;
      cj[0] = s0;
      cj[ldc] = s1;
      cj[2 * ldc] = s2;
      cj[3 * ldc] = s3;
    }
  }
  for (; j < n; ++j) {
    const double* bj = b + static_cast<long>(j) * ldb;
    double* cj = c + static_cast<long>(j) * ldc;
    int i = 0;
    for (; i + 4 <= m; i += 4) {
      __m256d s = _mm256_setzero_pd();
      for (int p = 0; p < k; ++p) {
        s = _mm256_fmadd_pd(_mm256_loadu_pd(a + static_cast<long>(p) * lda + i),
                            _mm256_broadcast_sd(bj + p), s);
      }
      _mm256_storeu_pd(cj + i, s);
    }
    for (; i < m; ++i) {
      double s = 0;
      for (int p = 0; p < k; ++p) s += a[static_cast<long>(p) * lda + i] * bj[p];
      cj[i] = s;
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
