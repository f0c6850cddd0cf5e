// The stages of `ecotraj reproduce` (reproduce.h), one file each, run in this order by
// Reproduce(). Each writes its tables to OUT/SYSTEM/results/ and prints them
// (Context::PrintTable), its plots beside them; a stage that returns bool returns false when one
// of its checks failed (the reason is in the log), which makes Reproduce return 3.
#pragma once

#include "ecotraj/experiments/reproduce/context.h"

namespace ecotraj::experiments::reproduce {

/// The grid and the two evaluation sets (ocp/dataset/generate.h: a finished set is reused);
/// table "datasets". False when an oracle solve failed.
bool DatasetStage(const Context& context);

/// Splits the grid 80/20 by sample into context->train_set / test_set and fills
/// context->models: a model file whose data hash (and member count) matches is reused, the
/// others are trained and saved; the energy-trained ensemble (nn-energy) is fine-tuned from nn
/// (so retrained whenever nn is) and reused only with the configured energy term and
/// iterations; table "training".
void TrainingStage(Context* context);

// The evaluation stages, after Context::ReadEvaluationTasks.

/// Saving vs the cubic prior inside / outside (Table III); tables "savings", per_task.csv;
/// savings.png, savings_violin.png. False when a plan failed.
bool SavingsStage(const Context& context);

/// Boundary violations of residual vs naive models on the grid and the evaluation sets; table
/// "ablation".
void AblationStage(const Context& context);

/// Boundary error over options.bc_tasks seeded random tasks inside and far outside; table
/// "boundary". False when a residual model's error exceeds 1e-12.
bool BoundaryStage(const Context& context);

/// Plan time per model at the dataset's sample rate vs the oracle and tf/10; table "timing",
/// timing.png.
void TimingStage(const Context& context);

/// Share of the OCP's saving vs the refine budget (iterations) from the energy-trained NN
/// planner's plans; table "refine", refine.png.
void RefineStage(const Context& context);

/// Joint limits on three seeded task sets (20 tasks each with options.quick, else 200): "box",
/// drawn as an inside evaluation set (the training box; a Cartesian grid's shortest joint
/// paths), and "wide", near the robot's home configuration, both with tf uniform in
/// [0.5, 1.5] s, and "fast", as wide with tf in [0.2, 0.5] s: how often the unconstrained optimum
/// (limits off) exceeds a limit, by kind; how the constrained solve (limits on) ends and what
/// feasibility costs in energy; how often the energy-trained NN planner's plan exceeds a limit
/// (CheckPlanLimits) and whether Refine on the constrained oracle (10 iterations per solve) repairs
/// it, in how long. Table "limits"; skipped (a log line) for a robot without limits.
void LimitsStage(const Context& context);

/// Table IV: the options.al_k most uncertain outside tasks added; table "active_learning".
/// Writes nothing when there are fewer outside tasks.
void ActiveLearningStage(const Context& context);

/// Prior, OCP, NN and GP trajectories of the first inside and outside task;
/// example_{inside,outside}.png.
void ExamplesStage(const Context& context);

}  // namespace ecotraj::experiments::reproduce
