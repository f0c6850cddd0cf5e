// A plan's candidates as trajectories of time: from a Prediction (candidate_predictor.h) in xi
// to q (rad), v (rad/s), a (rad/s^2) at t = xi tf,
//   residual models  q = p + r, v = (p' + r') / tf, a = (p'' + r'') / tf^2,
//   naive models     q = y, v = y' / tf, a = y'' / tf^2,
// p the cubic prior of the task (ocp/prior.h) and ' = d/dxi.
//
// EvaluateCandidate and the CandidateTrajectory view evaluate the regressor again at the
// requested times, in the workspace's buffers: they are valid until the next Plan on that
// workspace and must not run concurrently with other uses of it. They leave ws->result as it is.
// They evaluate the regressor in full precision: an ensemble planned with float32 layers
// (PlannerOptions::float32) is evaluated here with its double layers, so a trajectory's energy
// (ocp/energy.h's adaptive evaluator) sees no float rounding noise; the two differ by float
// rounding, ~1e-6 relative.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "ecotraj/learning/planner/planner.h"
#include "ecotraj/ocp/task.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::learning {

/// In place: the prediction (y, dy, ddy in q, v, a; n x >= count) at xi[0..count) to q, v, a.
void PredictionToTrajectory(const ocp::Task& task, bool residual, const double* xi, int count,
                            Eigen::Ref<Eigen::MatrixXd> q, Eigen::Ref<Eigen::MatrixXd> v,
                            Eigen::Ref<Eigen::MatrixXd> a) noexcept;

/// Candidate c (or Planner::kPolished) of the last successful plan on ws at times t[0..count)
/// (clamped to [0, tf]) into the first count columns of q, v, a. count <= planner.capacity();
/// allocates nothing.
void EvaluateCandidate(const Planner& planner, PlannerWorkspace* ws, int candidate, const double* t,
                       int count, Eigen::Ref<Eigen::MatrixXd> q, Eigen::Ref<Eigen::MatrixXd> v,
                       Eigen::Ref<Eigen::MatrixXd> a) noexcept;

/// The positions alone (the same q as EvaluateCandidate's): the network layers do a third of
/// the work (the GP's sample paths the same work).
void EvaluateCandidatePositions(const Planner& planner, PlannerWorkspace* ws, int candidate,
                                const double* t, int count, Eigen::Ref<Eigen::MatrixXd> q) noexcept;

/// Candidate c (or Planner::kPolished) of the last plan on ws as a trajectory (any sample
/// rate; see above for its lifetime; its EvaluatePositions is EvaluateCandidatePositions). Throws
/// InvalidArgument for a candidate index out of range or a workspace without a successful plan of
/// this planner.
std::unique_ptr<ocp::Trajectory> CandidateTrajectory(const Planner& planner, PlannerWorkspace* ws,
                                                     int candidate);

}  // namespace ecotraj::learning
