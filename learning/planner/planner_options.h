// The planner's settings (planner.h). Every field is checked by IsValid; the Planner refuses
// invalid options at construction.
#pragma once

#include <string>

namespace ecotraj::learning {

struct PlannerOptions {
  /// Bounds IsValid enforces: far past any useful setting, they keep the buffers a planner
  /// allocates at construction bounded.
  static constexpr int kMaxSamples = 10000;
  static constexpr int kMaxPriorFeatures = 4096;
  static constexpr int kMaxScoreIntervals = 256;
  static constexpr int kMaxPolishIterations = 100;

  int samples = 10;            ///< GP posterior sample functions (ignored for ensembles); <= kMax
  unsigned seed = 1;           ///< draws the GP sample functions
  int prior_features = 32;     ///< random Fourier features per GP prior sample; <= kMax
  int score_intervals = 4;     ///< Gauss intervals (8 nodes each) of the energy score; >= 1
  double output_rate_hz = 0;   ///< > 0: the returned trajectory sampled at this rate (PlanResult)
  double max_duration_s = 30;  ///< output capacity: with output_rate_hz > 0, longer tasks are
                               ///< refused (the buffers are sized from it); > 0
  /// How the output samples are made. false: quintic Hermite interpolation (quintic_hermite.h)
  /// of the returned prediction from its values and xi-derivatives at the evaluation points
  /// (Planner::evaluation_points()), computed for scoring anyway, so the output costs almost
  /// nothing at any rate. The ends, and so the boundary conditions, are reproduced exactly;
  /// elsewhere the output differs from the regressor by the interpolation error. true: the
  /// regressor is evaluated at every output point (for the ensemble mean: every member).
  bool exact_output = false;
  /// Gauss-Newton steps on the energy score around the best candidate (polish.h); 0 returns the
  /// best candidate, as the paper's planner does. Residual models only; >= 0.
  int polish_iterations = 4;
  /// Polish directions per joint s(xi) P_k(2 xi - 1), k < polish_basis (polish.h); in [0, 8].
  int polish_basis = 8;
  /// Gauss intervals (8 nodes each) of the rule the polish works on and scores its steps with
  /// (PlanResult::energy_j); 0: the score's own rule. Ranking the candidates needs only a coarse
  /// rule, but a polish with many directions on a coarse rule can lower the rule's error
  /// instead of the energy; on a finer rule only the best candidate (every candidate with
  /// polish_candidates) is evaluated at its nodes. In [0, kMaxScoreIntervals].
  int polish_intervals = 6;
  /// Whether every polish step forms the Gauss-Newton model anew (the RNEA derivatives at the
  /// polish's nodes, the matrix and its factor). false: the steps after the first are chord
  /// steps, the last model's matrix and Jacobian with the gradient at the current combination
  /// (from the torques its score computed), each a few times cheaper than a full step; a chord
  /// step that gains nothing is followed by a full step at the kept combination.
  bool polish_relinearize = false;
  /// Whether the other candidates are polish directions too (r_k - r_best, polish.h).
  bool polish_candidates = false;
  /// NN ensembles: the hidden and output layers in single precision (matmul.h's float kernels;
  /// the first layer, the output scaling by s(xi), the scores and the polish stay in double, so
  /// the boundary conditions still hold exactly). About twice as fast per network layer; the
  /// networks' outputs differ from double layers by float rounding (~1e-6 relative; the UR5e
  /// reproduction's shares of the OCP's saving agree to 0.01 %). false: every layer in double.
  /// Ignored for GPs.
  bool float32 = true;

  /// On failure returns false and writes the problem.
  bool IsValid(std::string* error) const;
};

}  // namespace ecotraj::learning
