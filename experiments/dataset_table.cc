// The paper's Table I (training datasets), reproduced: generates the grid dataset of each system
// from its config in experiments/datasets/ (oracle + SUNDIALS verification, all cores) into
// OUT/<system>/ (resuming what exists) and prints ours beside the paper's counts as Markdown.
//
//   ./build/experiments/dataset_table [--out DIR] [--systems pendulum,scara,ur5e] [--threads K]
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/experiments/common/arguments.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/generate.h"
#include "ecotraj/ocp/dataset/grid.h"

using namespace ecotraj;

namespace {

struct PaperRow {
  const char* system;
  int data;
  int trajectories;
  int rate_hz;
};
// The paper's Table I (for comparison only).
const PaperRow kPaper[] = {
    {"pendulum", 808, 8, 100}, {"scara", 43344, 144, 100}, {"ur5e", 33658, 231, 50}};

std::string Range(const ocp::GridAxis& a) {
  std::ostringstream os;
  os << std::setprecision(4) << "[" << a.lo << ", " << a.hi << "] x" << a.samples;
  return os.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "out/datasets";
  std::vector<std::string> systems = {"pendulum", "scara", "ur5e"};
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (!experiments::ParseOptions(
          argc, argv,
          {{"--out", [&](const std::string& v) { out = v; }},
           {"--systems", [&](const std::string& v) { systems = experiments::SplitCommas(v); }},
           {"--threads", [&](const std::string& v) { threads = std::atoi(v.c_str()); }}})) {
    std::cerr << "usage: dataset_table [--out DIR] [--systems a,b] [--threads K]\n";
    return 2;
  }
  if (threads < 1) {
    std::cerr << "error: --threads must be >= 1\n";
    return 1;
  }
  std::ostringstream table;
  table << "| system | # data (ours) | # data (paper) | # trajectories (ours) | # trajectories "
           "(paper) | failed | skipped poses | sampling [Hz] (ours / paper) | tf [s] | "
           "generation [s] |\n|---|---|---|---|---|---|---|---|---|---|\n";
  try {
    for (const std::string& system : systems) {
      const ocp::DatasetConfig config =
          ocp::ReadDatasetConfig(ocp::DatasetConfigDirectory() + "/" + system + ".json");
      const dynamics::Robot robot = dynamics::LoadRobot(config.robot);
      const ocp::GridExpansion tasks = ocp::ExpandGrid(config, robot);
      ocp::GenerateOptions options;
      options.threads = threads;
      const ocp::DatasetSummary s =
          ocp::GenerateDataset(config, robot, tasks, out + "/" + system, options);
      const PaperRow* paper = nullptr;
      for (const PaperRow& p : kPaper) {
        if (system == p.system) paper = &p;
      }
      table << "| " << system << " | " << s.samples << " | "
            << (paper ? std::to_string(paper->data) : "-") << " | " << s.trajectories << " | "
            << (paper ? std::to_string(paper->trajectories) : "-") << " | " << s.failed << " | "
            << tasks.skipped.size() << " | " << config.sample_rate_hz << " / "
            << (paper ? std::to_string(paper->rate_hz) : "-") << " | " << Range(config.tf) << " | "
            << std::fixed << std::setprecision(1) << s.wall_time_s
            << (s.computed == 0 ? " (resumed)" : "") << std::defaultfloat << std::setprecision(6)
            << " |\n";
      std::cerr << system << ": written to " << out << "/" << system << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  std::cout << table.str();
  return 0;
}
