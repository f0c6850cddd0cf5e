#include "ecotraj/experiments/reproduce/reproduce.h"

#include <iomanip>
#include <ostream>

#include "ecotraj/experiments/reproduce/context.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/experiments/reproduce/statistics.h"

namespace ecotraj::experiments {

int Reproduce(const std::string& system, const ReproduceOptions& options, std::ostream& out,
              std::ostream& log) {
  reproduce::Context context(system, options, out, log);
  const auto start = reproduce::Clock::now();
  bool passed = true;
  // Resumes: the dataset stage reuses finished sets, the training stage the models trained on
  // the same data; the evaluation stages always run.
  if (!reproduce::DatasetStage(context)) passed = false;
  reproduce::TrainingStage(&context);
  context.ReadEvaluationTasks();
  if (!reproduce::SavingsStage(context)) passed = false;
  reproduce::AblationStage(context);
  if (!reproduce::BoundaryStage(context)) passed = false;
  reproduce::TimingStage(context);
  reproduce::RefineStage(context);
  reproduce::LimitsStage(context);
  if (options.al_k > 0) reproduce::ActiveLearningStage(context);
  reproduce::ExamplesStage(context);
  log << system << ": done in " << std::fixed << std::setprecision(1)
      << reproduce::SecondsSince(start) << " s; results in " << context.results_dir << "\n";
  return passed ? 0 : 3;
}

}  // namespace ecotraj::experiments
