// The regressor settings per system, shared by `ecotraj train` and `ecotraj reproduce`: the
// paper's (Table II) hidden layers, weight decay, ensemble size, inducing points and GP sample
// count, and ours for the training budget: rows per trajectory in the NN data term (0: all),
// L-BFGS iterations, early-stopping patience and the interval of the test-loss evaluation.
#pragma once

#include <string>
#include <vector>

namespace ecotraj::experiments {

struct PaperSettings {
  std::vector<int> hidden;
  double weight_decay;
  int members;
  int samples_per_trajectory;
  int max_iterations;
  int patience;
  int test_interval;
  int inducing = 100;
  int gp_samples = 10;
};

inline PaperSettings PaperSettingsFor(const std::string& system) {
  if (system == "scara") return {{50, 50}, 1e-3, 10, 20, 4000, 100, 5, 100, 10};
  if (system == "ur5e") return {{100, 100}, 1e-1, 6, 10, 2000, 100, 5, 100, 10};
  return {{50, 50}, 1e-2, 10, 0, 2000, 100, 1, 100, 100};  // pendulum and any other system
}

}  // namespace ecotraj::experiments
