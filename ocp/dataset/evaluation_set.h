// Seeded random evaluation sets of a dataset config. Tasks are drawn uniformly (std::mt19937
// seeded with set.seed, so a seed gives the same set on every platform with the same standard
// library):
//   inside   start and goal coordinates within the training ranges, tf within the tf range
//            (off the grid almost surely);
//   outside  every coordinate range widened by set.margin on both sides and the tf range by
//            set.tf_margin, keeping only tasks with at least one coordinate outside its
//            training range.
// The config's requirements, the joint limits, reachability and the shortest joint paths
// (coordinate_map.h) apply as for the grid, and tf > 0.
#pragma once

#include "ecotraj/dynamics/robot_loader.h"
#include "ecotraj/ocp/dataset/config.h"
#include "ecotraj/ocp/dataset/grid.h"

namespace ecotraj::ocp {

/// Draws set.count tasks (indices 0..count-1; pairs_considered counts the draws). Throws
/// DatasetError for an invalid set (EvaluationSetConfig::IsValid) or when 1000 draws per task
/// do not give enough tasks.
GridExpansion DrawEvaluationSet(const DatasetConfig& config, const dynamics::Robot& robot,
                                const EvaluationSetConfig& set);

}  // namespace ecotraj::ocp
