#include "learning/matmul.h"

#include <Eigen/Core>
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

#ifdef ECOTRAJ_HAVE_AVX2_KERNEL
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
