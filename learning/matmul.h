// The kernels of the planner's candidate evaluation, for column-major doubles:
//   MatMul     C = A B (one network layer's pre-activations and their xi-derivatives,
//              Mlp::ForwardAlongInput; the GP's kernel rows times its weights);
//   TanhLayer  the tanh activation in forward mode: h = tanh z with dh, ddh from dz, ddz;
//   Exp        the GP's kernel values (gp_sample_paths.h);
//   SinCos     the GP prior samples' random Fourier features.
// On CPUs with AVX2 and FMA (checked once at run time) hand-vectorised kernels are used (unless
// the environment variable ECOTRAJ_NO_AVX2 is set); otherwise Eigen and the C library. Both paths
// agree up to the order of summation (MatMul) and a few units in the last place (TanhLayer: the
// vector tanh is (1 - e) / (1 + e), e = exp(-2|z|), by a degree-13 polynomial after range
// reduction; absolute error below 5e-16 on both paths). The four-lane tanh, exp and sin/cos
// themselves are in dynamics/base/avx2_math.h, shared with dynamics::RneaBatch. Allocates
// nothing.
#pragma once

namespace ecotraj::learning {

/// A: m x k (leading dimension lda >= m), B: k x n (ldb >= k), C: m x n (ldc >= m); C must not
/// overlap A or B.
void MatMul(const double* a, int lda, const double* b, int ldb, double* c, int ldc, int m, int k,
            int n);

/// In place over `size` entries: h = tanh(z); dh = (1 - h^2) dz;
/// ddh = (1 - h^2) ddz - 2 h (1 - h^2) dz^2 (the arrays must not overlap).
void TanhLayer(double* z, double* dz, double* ddz, long size);

/// In place over `size` entries: z = tanh(z), the same values as TanhLayer's h over `size`
/// entries (for a forward pass that needs no derivatives).
void Tanh(double* z, long size);

/// In place over `size` entries: x = exp(x) for x in [-700, 700] (relative error below 1e-15 on
/// the AVX2 path); entries below -700 give 0, above 700 exp(700), NaN gives NaN. Every entry
/// takes the same path whatever its position (a batch gives what each entry gives alone).
void Exp(double* x, long size);

/// sin and cos of `size` entries (the outputs must not overlap x or each other); absolute error
/// below 1e-15 for |x| <= 1e5 on the AVX2 path, entries beyond it (and non-finite ones) through
/// the C library, entry by entry. Every entry takes the same path whatever its position and its
/// neighbours, as for Exp.
void SinCos(const double* x, double* sin, double* cos, long size);

/// The same in single precision (the planner's float32 inference, PlannerOptions::float32):
/// MatMul up to the order of summation; TanhLayer's tanh within 2e-7 absolute of the exact one.
void MatMul(const float* a, int lda, const float* b, int ldb, float* c, int ldc, int m, int k,
            int n);
void TanhLayer(float* z, float* dz, float* ddz, long size);

/// Whether MatMul and TanhLayer use the AVX2/FMA kernels on this CPU.
bool MatMulUsesAvx2();

}  // namespace ecotraj::learning
