#include "ecotraj/experiments/reproduce/context.h"

#include <ostream>

#include "ecotraj/ocp/dataset/meta_file.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::experiments::reproduce {

namespace fs = std::filesystem;

Settings SettingsFor(const std::string& system, bool quick) {
  Settings s;
  static_cast<PaperSettings&>(s) = PaperSettingsFor(system);
  if (quick) {
    s.hidden = {8, 8};
    s.members = 3;
    s.gp_samples = 5;
    s.inducing = 20;
    s.max_iterations = 40;
    s.gp_iterations = 10;
    s.energy_iterations = 5;
    s.energy_intervals = 2;
  }
  return s;
}

std::vector<EvaluationTask> ReadEvaluationTasks(const std::string& dir) {
  const char* converged = ocp::ToString(ocp::SolveStatus::kConverged);
  std::vector<EvaluationTask> tasks;
  for (const ocp::TrajectoryRecord& r : ocp::ReadMetaFile(ocp::MetaFilePath(dir)).records) {
    if (r.status != converged) continue;
    EvaluationTask e;
    e.task = r.task;
    e.ocp_energy_j = r.energy_j;
    e.prior_energy_j = r.prior_energy_j;
    tasks.push_back(e);
  }
  return tasks;
}

Context::Context(const std::string& system_name, const ReproduceOptions& chain_options,
                 std::ostream& table_stream, std::ostream& log_stream)
    : system(system_name),
      options(chain_options),
      out(table_stream),
      log(log_stream),
      settings(SettingsFor(system, options.quick)),
      root(fs::path(options.out) / system),
      results_dir((root / "results").string()) {
  fs::create_directories(results_dir);
  fs::create_directories(root / "models");
  config = ocp::ReadDatasetConfig((fs::path(options.config_dir) / (system + ".json")).string());
  robot = dynamics::LoadRobot(config.robot);
}

std::string Context::DatasetDir(const std::string& set) const {
  return set == "grid" ? (root / "dataset").string() : (root / "dataset" / set).string();
}

std::string Context::ModelPath(const std::string& name) const {
  return (root / "models" / (name + ".json")).string();
}

void Context::ReadEvaluationTasks() {
  inside_tasks = reproduce::ReadEvaluationTasks(DatasetDir("inside"));
  outside_tasks = reproduce::ReadEvaluationTasks(DatasetDir("outside"));
  grid_tasks = reproduce::ReadEvaluationTasks(DatasetDir("grid"));
}

void Context::PrintTable(const Table& table, const std::string& name) const {
  Warn(table.Write(results_dir, name));
  out << "\n" << table.ToMarkdown() << "\n";
}

void Context::Warn(const Status& status) const {
  if (!status) log << "  warning: " << status.message << "\n";
}

}  // namespace ecotraj::experiments::reproduce
