// The paper-reproduction chain for one system: dataset -> training -> evaluation, as used by
// `ecotraj reproduce`. Every stage writes into OUT/SYSTEM/ and resumes: a finished dataset is
// reused (ocp/dataset/generate.h), and a model file whose data hash matches the dataset is not
// retrained.
//
//   OUT/SYSTEM/dataset/{,inside/,outside/}   the grid and the two evaluation sets (oracle optima)
//   OUT/SYSTEM/models/{nn,nn-energy,gp,naive-nn,naive-gp}.json   (nn-energy: nn fine-tuned
//                                            with the trainer's energy term, beyond the paper)
//   OUT/SYSTEM/results/                      CSV + Markdown tables, PNG plots (gnuplot):
//     training        train time and test RMSE per model
//     ablation        boundary violations of residual vs naive models on the training tasks and
//                     the two evaluation sets
//     boundary        boundary error over `bc_tasks` seeded random tasks inside and far outside
//     savings         saving vs the cubic prior, inside / outside: OCP, NN (best), muNN, GP
//                     (best), muGP, with the share of the OCP's saving (Table III for the
//                     pendulum), the same shares of the energy-trained NN (NNe, paper rule and
//                     polished), and the largest relative error of the planner's energy score
//                     against the adaptive evaluator; savings_violin.png; per_task.csv
//     timing          plan time per model (at the dataset's sample rate) vs the oracle on the
//                     same tasks and the real-time limit tf/10; timing.png
//     refine          share of the OCP's saving vs refine budget (iterations); refine.png
//     limits          robots with joint limits: 200 seeded tasks at tf in [0.5, 1.5] s, share of
//                     unconstrained optima over a limit (by kind), constrained outcomes, the
//                     energy cost of feasibility, NN plans over a limit and their repair by refine
//     active_learning Table IV: the `al_k` most uncertain outside tasks added, savings before and
//                     after, against the OCP (GP warm-started refit with 5 inducing points
//                     added per task, NN members fine-tuned from their weights)
//     example_{inside,outside}.png   prior, OCP, NN, GP trajectories of one task each
// Savings are (E_prior - E) / E_prior with every energy from the adaptive evaluator
// (ocp/energy.h), including the OCP's; "share" = mean saving of the model / mean saving of the
// OCP over the same tasks.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace ecotraj::experiments {

struct ReproduceOptions {
  std::string out;         ///< output folder
  std::string config_dir;  ///< folder of SYSTEM.json dataset configs
  int threads = 2;
  /// Small models and sets for a quick check (the test suite): 3 members of 8,8, 40 L-BFGS
  /// iterations, 20 inducing points, 5 GP samples, 500 boundary tasks.
  bool quick = false;
  int bc_tasks = 10000;  ///< random tasks inside and outside for the boundary check (each)
  int al_k = 4;          ///< tasks added by active learning
};

/// Runs the chain for `system` (a config file name in config_dir). Progress goes to `log`, the
/// tables (Markdown, with the paper's numbers beside ours) to `out`. Returns 0, or 3 when a
/// stage failed (the message is in `log`). Throws for unusable input (configs, folders).
int Reproduce(const std::string& system, const ReproduceOptions& options, std::ostream& out,
              std::ostream& log);

}  // namespace ecotraj::experiments
