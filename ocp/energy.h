// The energy of any trajectory, evaluated independently of the solver's residuals:
//     E = int_0^tf P dt,   P = sum_i r_i u_i^2 + v_i u_i,   u = RNEA(q, v, a) + friction.
// Composite Gauss-Legendre quadrature (8 nodes per interval) over uniform intervals aligned with
// the trajectory's smooth pieces, doubling
// the number of intervals until two successive values agree to `relative_tolerance`. The oracle's
// optimum, the prior and every learned candidate are scored by this one function.
#pragma once

#include <Eigen/Core>
#include <string>

#include "ecotraj/dynamics/model.h"
#include "ecotraj/ocp/trajectory.h"

namespace ecotraj::ocp {

struct EnergyOptions {
  int initial_intervals = 32;
  int max_intervals = 1 << 14;
  double relative_tolerance = 1e-10;  ///< on |E_2N - E_N| / max(|E_2N|, joule_2N)

  /// False (with a message naming the field) unless 1 <= initial_intervals <= max_intervals and
  /// relative_tolerance is finite and > 0.
  bool IsValid(std::string* error) const;
};

struct EnergyReport {
  double energy_j = 0.0;      ///< signed integral of P (regenerated energy counts negative)
  double joule_j = 0.0;       ///< int sum r_i u_i^2
  double mechanical_j = 0.0;  ///< int sum v_i u_i
  double friction_j = 0.0;    ///< int sum v_i tau_friction_i (part of mechanical_j)
  double peak_power_w = 0.0;  ///< max |P| over the quadrature nodes
  int intervals = 0;          ///< intervals of the accepted estimate
  bool converged = false;     ///< tolerance met before max_intervals
};

/// Adaptive evaluation (see the file comment). Never throws.
EnergyReport EvaluateEnergy(const dynamics::Model& model, const Trajectory& trajectory,
                            const EnergyOptions& options = {});

/// One fixed-resolution estimate with about `intervals` Gauss intervals, split evenly over the
/// trajectory's smooth pieces (no adaptivity).
EnergyReport EvaluateEnergyFixed(const dynamics::Model& model, const Trajectory& trajectory,
                                 int intervals);

/// The rule EvaluateEnergyFixed applies on one smooth piece [t0, t1]: `intervals` uniform
/// intervals of 8 Gauss-Legendre nodes each. Writes the 8 * intervals nodes and weights to
/// `t` and `w` (which must have that many entries); allocates nothing.
void EnergyQuadrature(double t0, double t1, int intervals, Eigen::Ref<Eigen::VectorXd> t,
                      Eigen::Ref<Eigen::VectorXd> w);
constexpr int kEnergyGaussPoints = 8;

/// Adds one quadrature node to `report`: weight w, joint velocities v and the torques u (with
/// friction, as dynamics::Rnea returns them) and their friction part. The power is
/// sum r_i u_i^2 + v_i u_i; peak_power_w is updated. energy_j is not touched (it is
/// joule_j + mechanical_j once all nodes are in). Allocates nothing.
void AccumulatePower(const dynamics::Model& model, double w,
                     const Eigen::Ref<const Eigen::VectorXd>& v,
                     const Eigen::Ref<const Eigen::VectorXd>& u,
                     const Eigen::Ref<const Eigen::VectorXd>& tau_friction, EnergyReport* report);

}  // namespace ecotraj::ocp
