#include "ecotraj/ocp/dataset/grid.h"

#include <utility>

#include "ecotraj/ocp/dataset/coordinate_map.h"

namespace ecotraj::ocp {
namespace {

// The points of the product of `axes`, the first axis slowest.
std::vector<Eigen::VectorXd> Product(const std::vector<GridAxis>& axes) {
  std::vector<Eigen::VectorXd> out(1, Eigen::VectorXd(axes.size()));
  for (size_t a = 0; a < axes.size(); ++a) {
    std::vector<Eigen::VectorXd> next;
    for (const Eigen::VectorXd& partial : out) {
      for (double x : axes[a].Values()) {
        Eigen::VectorXd p = partial;
        p(a) = x;
        next.push_back(p);
      }
    }
    out.swap(next);
  }
  return out;
}

}  // namespace

GridExpansion ExpandGrid(const DatasetConfig& config, const dynamics::Robot& robot) {
  if (!config.cartesian && static_cast<int>(config.start.size()) != robot.model.nv()) {
    throw DatasetError(config.source + ": the joint grid has " +
                       std::to_string(config.start.size()) + " axes, the " + robot.name + " has " +
                       std::to_string(robot.model.nv()) + " joints");
  }
  const CoordinateMap map(config, robot);
  GridExpansion out;
  const std::vector<Eigen::VectorXd> starts = Product(config.start), goals = Product(config.goal);
  // Joint configurations per grid point (IK once per pose); a goal's 2pi-equivalents are chosen
  // per pair, relative to its start (MakeTask).
  auto joints_of = [&](const std::vector<Eigen::VectorXd>& points, const char* what) {
    std::vector<std::pair<bool, Eigen::VectorXd>> q(points.size());
    for (size_t k = 0; k < points.size(); ++k) {
      std::string why;
      q[k].first = map.ToJoints(points[k], &q[k].second, &why);
      if (!q[k].first) out.skipped.push_back(std::string(what) + " " + why);
    }
    return q;
  };
  const auto q_starts = joints_of(starts, "start");
  const auto q_goals = joints_of(goals, "goal");
  for (double tf : config.tf.Values()) {
    for (size_t a = 0; a < starts.size(); ++a) {
      for (size_t b = 0; b < goals.size(); ++b) {
        ++out.pairs_considered;
        if (!AllHold(config.requirements, starts[a], goals[b])) {
          ++out.pairs_filtered;
          continue;
        }
        if (!q_starts[a].first || !q_goals[b].first) continue;
        GridTask t;
        t.index = static_cast<int>(out.tasks.size());
        t.task = map.MakeTask(q_starts[a].second, q_goals[b].second, tf);
        t.start_coordinates = starts[a];
        t.goal_coordinates = goals[b];
        out.tasks.push_back(t);
      }
    }
  }
  if (out.tasks.empty()) {
    throw DatasetError(config.source + ": the grid has no task (" +
                       std::to_string(out.pairs_considered) + " pairs, " +
                       std::to_string(out.pairs_filtered) + " removed by the requirements, " +
                       std::to_string(out.skipped.size()) + " poses skipped)");
  }
  return out;
}

}  // namespace ecotraj::ocp
