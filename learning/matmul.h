// The two kernels of the batched forward mode through a network (Mlp::ForwardAlongInput, the
// planner's candidate evaluation), for column-major doubles:
//   MatMul     C = A B (one layer's pre-activations and their xi-derivatives);
//   TanhLayer  the tanh activation in forward mode: h = tanh z with dh, ddh from dz, ddz.
// On CPUs with AVX2 and FMA (checked once at run time) hand-vectorised kernels are used (unless
// the environment variable ECOTRAJ_NO_AVX2 is set); otherwise Eigen. Both paths agree up to the
// order of summation (MatMul) and a few units in the last place (TanhLayer: the vector tanh is
// (1 - e) / (1 + e), e = exp(-2|z|), by a degree-13 polynomial after range reduction; absolute
// error below 5e-16 on both paths). Allocates nothing.
#pragma once

namespace ecotraj::learning {

/// A: m x k (leading dimension lda >= m), B: k x n (ldb >= k), C: m x n (ldc >= m); C must not
/// overlap A or B.
void MatMul(const double* a, int lda, const double* b, int ldb, double* c, int ldc, int m, int k,
            int n);

/// In place over `size` entries: h = tanh(z); dh = (1 - h^2) dz;
/// ddh = (1 - h^2) ddz - 2 h (1 - h^2) dz^2 (the arrays must not overlap).
void TanhLayer(double* z, double* dz, double* ddz, long size);

/// The same in single precision (the planner's float32 inference, PlannerOptions::float32):
/// MatMul up to the order of summation; TanhLayer's tanh within 2e-7 absolute of the exact one.
void MatMul(const float* a, int lda, const float* b, int ldb, float* c, int ldc, int m, int k,
            int n);
void TanhLayer(float* z, float* dz, float* ddz, long size);

/// Whether MatMul and TanhLayer use the AVX2/FMA kernels on this CPU.
bool MatMulUsesAvx2();

}  // namespace ecotraj::learning
