#include <algorithm>
#include <iomanip>
#include <optional>
#include <ostream>
#include <string>

#include "ecotraj/experiments/reproduce/paper_results.h"
#include "ecotraj/experiments/reproduce/progress.h"
#include "ecotraj/experiments/reproduce/stages.h"
#include "ecotraj/experiments/reproduce/statistics.h"
#include "ecotraj/ocp/dataset/evaluation_set.h"
#include "ecotraj/ocp/dataset/generate.h"
#include "ecotraj/ocp/dataset/grid.h"

namespace ecotraj::experiments::reproduce {

bool DatasetStage(const Context& context) {
  const auto start = Clock::now();
  const ocp::DatasetConfig& config = context.config;
  ocp::GenerateOptions generate;
  generate.threads = context.options.threads;
  Table table({"set",
               "trajectories",
               "samples",
               "failed",
               {"time_s", "%.1f"},
               "paper_trajectories",
               "paper_samples"},
              context.system + ": datasets (Table I)");
  bool passed = true;
  for (const std::string set : {"grid", "inside", "outside"}) {
    const ocp::GridExpansion tasks =
        set == "grid" ? ocp::ExpandGrid(config, context.robot)
                      : ocp::DrawEvaluationSet(config, context.robot,
                                               set == "inside" ? config.inside : config.outside);
    Progress progress(context.log, "  " + context.system + " dataset " + set, "trajectories");
    generate.progress = [&progress](int done, int total) { progress(done, total); };
    const ocp::DatasetSummary summary =
        ocp::GenerateDataset(config, context.robot, tasks, context.DatasetDir(set), generate);
    if (summary.failed > 0) passed = false;
    const std::optional<PaperDataset> paper =
        set == "grid" ? PaperTable1(context.system) : std::nullopt;
    table.AddRow({set, summary.trajectories, summary.samples, summary.failed, summary.wall_time_s,
                  paper ? Cell(paper->trajectories) : Cell(),
                  paper ? Cell(paper->samples) : Cell()});
  }
  context.log << context.system << ": datasets ready in " << std::fixed << std::setprecision(1)
              << SecondsSince(start) << " s\n";
  context.PrintTable(table, "datasets");
  return passed;
}

}  // namespace ecotraj::experiments::reproduce
