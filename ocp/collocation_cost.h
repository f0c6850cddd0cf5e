// One quadrature node of the oracle's least-squares problem (internal to ocp/; see
// min_energy_problem.h for the formulation). Kept out of public headers: it includes Ceres.
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <vector>

#include "dynamics/data.h"
#include "dynamics/model.h"
#include "ocp/bspline.h"
#include "ocp/task.h"

namespace ecotraj::ocp {

/// A Gauss node: xi, weight on [0, 1], the first non-zero basis index and the basis values.
struct CollocationNode {
  double xi = 0.0;
  double weight = 0.0;
  int first = 0;
  double n0[UniformBSpline::kMaxDegree + 1] = {};
  double n1[UniformBSpline::kMaxDegree + 1] = {};
  double n2[UniformBSpline::kMaxDegree + 1] = {};
};

/// All Gauss nodes of a basis, `points` per B-spline interval.
class CollocationGrid {
 public:
  CollocationGrid(const UniformBSpline& basis, int points);
  const std::vector<CollocationNode>& nodes() const { return nodes_; }

 private:
  std::vector<CollocationNode> nodes_;
};

/// Residual of the Coulomb energy density f(v) = v tanh(v / eps) of one joint whose total motion
/// has sign sigma (+1, -1 or 0), and its derivative:
///     sigma != 0:  psi(v) = sqrt(f(v) - sigma v + kappa eps),  kappa = 0.3 > max_x x (1 - tanh x)
///     sigma == 0:  psi(v) = sign(v) sqrt(f(v))
/// Both are smooth. Because the quadrature integrates v exactly, sum_k w_k sigma v_k = sigma dq is
/// the same for every trajectory, so int f dt and int psi^2 dt differ by a constant: the optimum
/// is unchanged. The shift removes the huge Gauss-Newton curvature that sqrt(f) ~ sqrt|v| would
/// put on every node moving in the task's direction, where f is in fact linear.
double CoulombResidual(double v, double eps, double sigma, double* derivative);
constexpr double kCoulombShift = 0.3;

/// Residuals of one node for the free coefficient columns in its support. Parameter block b is
/// the n-vector c_j of basis slot slots[b] (j = node.first + slots[b]). Residual layout: n torque
/// rows sqrt(w r_i) u_i, then one row sqrt(w f_v,i) v_i per joint with f_v > 0, then one row
/// sqrt(w f_c,i) psi(v_i) per joint with f_c > 0 (w = weight * tf).
class CollocationCost : public ceres::CostFunction {
 public:
  CollocationCost(const dynamics::Model& model, const Task& task, const CollocationNode& node,
                  const std::vector<int>& slots);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const dynamics::Model& model_;
  CollocationNode node_;
  std::vector<int> slots_;
  double tf_;
  Eigen::VectorXd prior_q_, prior_v_, prior_a_;
  Eigen::VectorXd sqrt_r_;  // sqrt(w r_i)
  std::vector<int> viscous_joints_, coulomb_joints_;
  Eigen::VectorXd sqrt_fv_, sqrt_fc_;  // per listed joint
  Eigen::VectorXd coulomb_sigma_;      // sign(qf_i - q0_i) per Coulomb joint
  mutable dynamics::Data data_;
  mutable Eigen::VectorXd q_, v_, a_;
  mutable Eigen::MatrixXd du_;
  mutable Eigen::VectorXd dphi_;
};

}  // namespace ecotraj::ocp
