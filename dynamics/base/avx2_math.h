// The planner's and the batched dynamics' elementary functions on four doubles, for AVX2 and FMA
// (inline; include only in a source file whose callers check the CPU first, as
// learning/matmul.cc and dynamics/rnea_batch.cc do). Internal: not installed.
//   Avx2Tanh     tanh, absolute error below 5e-16;
//   Avx2Exp      exp on [-700, 700] (0 below, NaN kept), relative error below 1e-15;
//   Avx2SinCos4  sin and cos of four entries, absolute error below 1e-15 for |x| <= 1e5 (beyond
//                it, and for non-finite entries, the C library's values lane by lane).
#pragma once

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <cmath>

namespace ecotraj::avx2 {

// 1/n!, n = 0 .. 13 (the exp polynomial), and the Taylor coefficients of sin(r)/r and cos(r) in
// z = r^2, (-1)^n / (2n+1)! and (-1)^n / (2n)!, n = 0 .. 8.
constexpr double kInvFactorial[14] = {1.0,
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
constexpr double kSinTaylor[9] = {1.0,
                                  -1.0 / 6,
                                  1.0 / 120,
                                  -1.0 / 5040,
                                  1.0 / 362880,
                                  -1.0 / 39916800,
                                  1.0 / 6227020800.0,
                                  -1.0 / 1307674368000.0,
                                  1.0 / 355687428096000.0};
constexpr double kCosTaylor[9] = {1.0,
                                  -1.0 / 2,
                                  1.0 / 24,
                                  -1.0 / 720,
                                  1.0 / 40320,
                                  -1.0 / 3628800,
                                  1.0 / 479001600,
                                  -1.0 / 87178291200.0,
                                  1.0 / 20922789888000.0};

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

// exp of 4 doubles, as in Avx2Tanh: x = k ln 2 + r, exp(r) by its Taylor polynomial of degree 13,
// 2^k from the exponent bits. x is clamped to [-700, 700]; below -700 the result is 0, NaN stays.
__attribute__((target("avx2,fma"))) inline __m256d Avx2Exp(__m256d x) {
  const __m256d lo = _mm256_set1_pd(-700.0), in = x;
  const __m256d underflow = _mm256_cmp_pd(x, lo, _CMP_LT_OQ);
  const __m256d nan = _mm256_cmp_pd(x, x, _CMP_UNORD_Q);
  x = _mm256_min_pd(_mm256_max_pd(x, lo), _mm256_set1_pd(700.0));
  const __m256d k = _mm256_round_pd(_mm256_mul_pd(x, _mm256_set1_pd(1.4426950408889634)),
                                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256d r = _mm256_fnmadd_pd(k, _mm256_set1_pd(0.6931471805599453), x);
  r = _mm256_fnmadd_pd(k, _mm256_set1_pd(2.3190468138462996e-17), r);
  __m256d p = _mm256_set1_pd(kInvFactorial[13]);
  for (int n = 12; n >= 0; --n) p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(kInvFactorial[n]));
  const __m256i ki = _mm256_cvtepi32_epi64(_mm256_cvtpd_epi32(k));
  const __m256d two_k =
      _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_add_epi64(ki, _mm256_set1_epi64x(1023)), 52));
  return _mm256_blendv_pd(_mm256_andnot_pd(underflow, _mm256_mul_pd(p, two_k)), in, nan);
}

// sin and cos of 4 doubles: x = k pi/2 + r (pi/2 in three parts, each product exact in an FMA),
// |r| <= pi/4, sin r and cos r by their Taylor polynomials to r^17 and r^16 (truncation below
// 1e-17), then the quadrant k mod 4 swaps and negates them. An entry beyond |x| = 1e5 (or not
// finite) is left to the C library, lane by lane, so every entry gets the same value whatever
// its neighbours.
__attribute__((target("avx2,fma"))) inline void Avx2SinCos4(const double* x, double* sn,
                                                            double* cs) {
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  __m256d v = _mm256_loadu_pd(x);
  // Not (|v| <= 1e5) catches NaN too; those lanes are computed from 0, then replaced.
  const __m256d far = _mm256_cmp_pd(_mm256_and_pd(v, abs_mask), _mm256_set1_pd(1e5), _CMP_NLE_UQ);
  v = _mm256_andnot_pd(far, v);
  const __m256i one = _mm256_set1_epi64x(1), two = _mm256_set1_epi64x(2);
  const __m256d k = _mm256_round_pd(_mm256_mul_pd(v, _mm256_set1_pd(0.6366197723675814)),
                                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256d r = _mm256_fnmadd_pd(k, _mm256_set1_pd(1.5707963267948966), v);
  r = _mm256_fnmadd_pd(k, _mm256_set1_pd(6.123233995736766e-17), r);
  r = _mm256_fnmadd_pd(k, _mm256_set1_pd(-1.4973849048591698e-33), r);
  const __m256d z = _mm256_mul_pd(r, r);
  // sin r = r (1 - z/3! + z^2/5! - ... + z^8/17!), cos r = 1 - z/2! + ... + z^8/16!.
  __m256d ps = _mm256_set1_pd(kSinTaylor[8]), pc = _mm256_set1_pd(kCosTaylor[8]);
  for (int n = 7; n >= 0; --n) {
    ps = _mm256_fmadd_pd(ps, z, _mm256_set1_pd(kSinTaylor[n]));
    pc = _mm256_fmadd_pd(pc, z, _mm256_set1_pd(kCosTaylor[n]));
  }
  const __m256d sin_r = _mm256_mul_pd(ps, r), cos_r = pc;
  const __m256i q = _mm256_cvtepi32_epi64(_mm256_cvtpd_epi32(k));
  const __m256d swap = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(q, one), one));
  // Quadrants 2, 3 negate the sine; 1, 2 the cosine (bit 1 of q and of q + 1).
  const __m256d sin_sign = _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_and_si256(q, two), 62));
  const __m256d cos_sign =
      _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_and_si256(_mm256_add_epi64(q, one), two), 62));
  _mm256_storeu_pd(sn, _mm256_xor_pd(_mm256_blendv_pd(sin_r, cos_r, swap), sin_sign));
  _mm256_storeu_pd(cs, _mm256_xor_pd(_mm256_blendv_pd(cos_r, sin_r, swap), cos_sign));
  const int lanes = _mm256_movemask_pd(far);
  for (int e = 0; e < 4; ++e) {
    if (lanes & (1 << e)) ::sincos(x[e], sn + e, cs + e);
  }
}

}  // namespace ecotraj::avx2

#endif  // __x86_64__ && __GNUC__
