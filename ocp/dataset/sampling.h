// Sampling a solved task into dataset rows (samples_file.h). A trajectory of duration tf sampled
// at rate f gives K + 1 rows, K = max(1, ceil(tf f - 1e-9)): t_k = k / f for k < K and t_K = tf
// exactly (xi = 1), so both ends are included and the last interval may be shorter.
#pragma once

#include "ecotraj/ocp/dataset/samples_file.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::ocp {

/// K above: the number of sampling intervals of a trajectory lasting tf s at rate_hz.
int SampleIntervals(double tf, double rate_hz);

/// The rows of `trajectory`, a solution of `task`, under trajectory id `traj`. For the oracle's
/// ResidualSplineTrajectory the residual is its spline residual r(xi), exactly 0 at xi = 0 and 1,
/// and the prior its own; for any other trajectory residual = q(t) - p(t) with the task's cubic
/// prior p. q = prior + residual. Throws InvalidArgument for a rate that is not finite and > 0,
/// joint counts of task and trajectory that differ, different durations, or a spline of another
/// task.
SampleRows SampleTrajectory(const Task& task, const Trajectory& trajectory, double rate_hz,
                            int traj);

}  // namespace ecotraj::ocp
