// C = A B for column-major double matrices, the inner product of the planner's batched network
// evaluation. On CPUs with AVX2 and FMA (checked once at run time) a register-blocked kernel is
// used (unless the environment variable ECOTRAJ_NO_AVX2 is set); otherwise Eigen's product. Both
// give the same result up to the order of summation. Allocates nothing.
#pragma once

namespace ecotraj::learning {

/// A: m x k (leading dimension lda >= m), B: k x n (ldb >= k), C: m x n (ldc >= m); C must not
/// overlap A or B.
void MatMul(const double* a, int lda, const double* b, int ldb, double* c, int ldc, int m, int k,
            int n);

/// Whether MatMul uses the AVX2/FMA kernel on this CPU.
bool MatMulUsesAvx2();

}  // namespace ecotraj::learning
