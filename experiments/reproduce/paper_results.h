// The paper's numbers, printed in columns beside ours: its Table I (the training grids), its
// ablation (the naive models' boundary violations), Table III (savings, pendulum) and Table IV
// (active learning, pendulum). std::nullopt where the paper gives no number.
#pragma once

#include <optional>
#include <string>

namespace ecotraj::experiments::reproduce {

/// Table I: trajectories and samples of the training grid (pendulum, scara, ur5e).
struct PaperDataset {
  int trajectories, samples;
};
inline std::optional<PaperDataset> PaperTable1(const std::string& system) {
  if (system == "pendulum") return PaperDataset{8, 808};
  if (system == "scara") return PaperDataset{144, 43344};
  if (system == "ur5e") return PaperDataset{231, 33658};
  return std::nullopt;
}

/// The ablation: mean boundary violation of the naive models on the training tasks, rad (shown
/// for every system).
inline double PaperNaiveBoundaryError(bool gp) { return gp ? 0.3 : 0.2; }

/// Table III: mean saving vs the cubic prior on the pendulum, %, inside or outside the training
/// data.
struct PaperSavings {
  double ocp, nn, mu_nn, gp, mu_gp;
};
inline std::optional<PaperSavings> PaperTable3(const std::string& system, bool inside) {
  if (system != "pendulum") return std::nullopt;
  return inside ? PaperSavings{28.5, 25.8, 25.2, 21.8, 18.5}
                : PaperSavings{31.6, 6.8, 5.0, 2.8, 0.4};
}

/// Table IV: active learning on the pendulum, saving vs the cubic prior on the added tasks, %,
/// before and after, and the OCP's on them.
struct PaperActiveLearning {
  double before, after, ocp;
};
inline std::optional<PaperActiveLearning> PaperTable4(const std::string& system, bool gp) {
  if (system != "pendulum") return std::nullopt;
  return gp ? PaperActiveLearning{2.98, 50.93, 53.84} : PaperActiveLearning{17.63, 49.65, 55.46};
}

}  // namespace ecotraj::experiments::reproduce
