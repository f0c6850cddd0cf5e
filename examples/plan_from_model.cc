// Plans a task with a learned planner loaded from a model file (ecotraj train writes them):
// candidates from the regressor, each scored by its energy, the best returned and polished, with
// its uncertainty and the trajectory sampled at 50 Hz.
//   plan_from_model MODEL.json ROBOT q0 qf tf   (q0, qf comma-separated)
#include <cstdio>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/learning/planner/model_loading.h"
#include "ecotraj/learning/planner/planner.h"

Eigen::VectorXd Parse(const std::string& text) {
  std::vector<double> x;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) x.push_back(std::stod(item));
  return Eigen::Map<Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
}

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: plan_from_model MODEL.json ROBOT q0 qf tf\n");
    return 2;
  }
  try {
    const ecotraj::dynamics::Robot robot = ecotraj::dynamics::LoadRobot(argv[2]);
    ecotraj::learning::PlannerOptions options;
    options.output_rate_hz = 50;
    // The planner is immutable and can be shared by threads; each thread plans in a workspace.
    const ecotraj::learning::Planner planner = ecotraj::learning::MakePlanner(
        robot.model, ecotraj::learning::LoadAnyModel(argv[1]), options);
    ecotraj::learning::PlannerWorkspace workspace(planner);

    const ecotraj::ocp::Task task{Parse(argv[3]), Parse(argv[4]), std::stod(argv[5])};
    const ecotraj::learning::PlanStatus status = planner.Plan(task, &workspace);  // no throw
    if (status != ecotraj::learning::PlanStatus::kOk) {
      std::fprintf(stderr, "not planned (%s): %s\n", ecotraj::learning::ToString(status),
                   planner.DescribeInvalidTask(task).c_str());
      return 3;
    }
    const ecotraj::learning::PlanResult& r = workspace.result;
    std::printf("%s: energy %.4f J, cubic prior %.4f J, saving %.1f %%, uncertainty %.2e rad\n",
                planner.ReturnedName(r).c_str(), r.energy_j, r.prior_energy_j, 100 * r.saving,
                r.uncertainty);
    std::printf("%d samples at 50 Hz, boundary error %.1e, planned in %.3f ms\n", r.points,
                r.boundary_error, 1e3 * r.plan_time_s);
    return 0;
  } catch (const std::exception& e) {  // ecotraj::Error: the message names the problem
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
