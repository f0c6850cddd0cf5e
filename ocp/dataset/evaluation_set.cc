#include "ecotraj/ocp/dataset/evaluation_set.h"

#include <algorithm>
#include <random>
#include <string>
#include <utility>

#include "ecotraj/ocp/dataset/coordinate_map.h"

namespace ecotraj::ocp {

GridExpansion DrawEvaluationSet(const DatasetConfig& config, const dynamics::Robot& robot,
                                const EvaluationSetConfig& set) {
  std::string why;
  if (!set.IsValid(&why)) throw DatasetError(config.source + ": evaluation set: " + why);
  const CoordinateMap map(config, robot);
  GridExpansion out;
  std::mt19937 rng(set.seed);
  auto uniform = [&](double lo, double hi) {
    return lo == hi ? lo : std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  const size_t dims = config.start.size();
  const int max_draws = 1000 * std::max(1, set.count);
  while (static_cast<int>(out.tasks.size()) < set.count && out.pairs_considered < max_draws) {
    ++out.pairs_considered;
    Eigen::VectorXd s(dims), g(dims);
    bool outside = false;
    for (size_t i = 0; i < dims; ++i) {
      for (auto [axis, x] :
           {std::pair{&config.start[i], &s(i)}, std::pair{&config.goal[i], &g(i)}}) {
        const double lo = std::min(axis->lo, axis->hi), hi = std::max(axis->lo, axis->hi);
        *x = uniform(lo - set.margin, hi + set.margin);
        outside = outside || *x < lo || *x > hi;
      }
    }
    const double tf = uniform(config.tf.lo - set.tf_margin, config.tf.hi + set.tf_margin);
    if (set.outside != outside || !(tf > 0.0) || !AllHold(config.requirements, s, g)) {
      ++out.pairs_filtered;
      continue;
    }
    Eigen::VectorXd q0, qf;
    if (!map.ToJoints(s, &q0, &why) || !map.ToJoints(g, &qf, &why)) {
      ++out.pairs_filtered;
      continue;
    }
    GridTask t;
    t.index = static_cast<int>(out.tasks.size());
    t.task = map.MakeTask(q0, qf, tf);
    t.start_coordinates = s;
    t.goal_coordinates = g;
    out.tasks.push_back(t);
  }
  if (static_cast<int>(out.tasks.size()) < set.count) {
    throw DatasetError(config.source + ": could only draw " + std::to_string(out.tasks.size()) +
                       " of " + std::to_string(set.count) + " evaluation tasks");
  }
  return out;
}

}  // namespace ecotraj::ocp
