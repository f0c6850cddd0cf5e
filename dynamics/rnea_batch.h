// Inverse dynamics of many states of one robot at once. The planner's energy scores and the limits
// checks evaluate Rnea (rnea.h) at dozens of quadrature nodes or samples of one trajectory; here
// the states run side by side, one per SIMD lane (four with AVX2 and FMA when the CPU has them,
// checked once, unless ECOTRAJ_NO_AVX2 is set; two with SSE2 otherwise), with the joints' constant
// data laid out flat and every joint's transform applied as its fixed placement rotation followed
// by the rotation about its axis (no 3 x 3 product per joint and state). On the AVX2 path sin, cos
// and the friction's tanh are the vector ones of the planner's kernels (dynamics/base/avx2_math.h,
// errors below 1e-15), on the baseline the C library's.
//
// Same model, convention and friction as Rnea: tau = M(q) a + C(q, v) v + g(q) + J_r a + f_v v +
// f_c tanh(v / eps). The results equal Rnea's up to rounding (the order of the operations
// differs; relative error below 1e-12 of the torques' scale, tests/dynamics/rnea_batch_test.cc).
// A model with a joint axis that is not a coordinate axis (+-e_k) is computed by Rnea one state at
// a time, through the caller's Data. Allocates nothing.
#pragma once

#include <vector>

#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/model.h"

namespace ecotraj::dynamics {

class RneaBatch {
 public:
  /// Copies what it needs of `model` except for the fallback, which uses `model` itself: it must
  /// outlive the batch.
  explicit RneaBatch(const Model& model);
  RneaBatch(const Model&& model) = delete;

  const Model& model() const { return *model_; }
  /// Whether the states run side by side (every joint axis is +-e_k).
  bool vectorized() const { return vectorized_; }

  /// For every state g < count, column g of q, v and a (each n x count, column-major with leading
  /// dimension ld >= n; a == nullptr: zero accelerations): column g of tau (leading dimension
  /// ld_out >= n) = the total torque Rnea puts in data.tau, and, unless tau_friction is nullptr,
  /// column g of tau_friction (same leading dimension) = its friction part. `data` (a Data of
  /// this model) is written only by the fallback. Outputs must not overlap inputs.
  void Compute(int count, const double* q, const double* v, const double* a, int ld, double* tau,
               double* tau_friction, int ld_out, Data* data) const noexcept;

  /// The flat per-joint constants (public for the kernel in rnea_batch.cc).
  struct Joint {
    double rotation[9] = {};  ///< placement rotation R0, row-major
    double r[3] = {};         ///< placement translation, m
    int k = 2, k1 = 0, k2 = 1;
    double sign = 1.0;                              ///< axis = sign e_k
    double mass = 0.0, h[3] = {}, inertia[9] = {};  ///< local inertia (row-major I_O)
    double viscous = 0.0, coulomb = 0.0, smoothing = 1.0, reflected = 0.0;
  };

 private:
  const Model* model_;
  std::vector<Joint> joints_;
  double gravity_[3] = {};
  bool vectorized_ = false;
};

}  // namespace ecotraj::dynamics
