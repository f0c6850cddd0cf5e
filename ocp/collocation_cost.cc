#include "ecotraj/ocp/collocation_cost.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include "ecotraj/dynamics/rnea_derivatives.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::ocp {

CollocationGrid::CollocationGrid(const BSplineBasis& basis, int points) {
  std::vector<double> gx, gw;
  GaussLegendre01(points, &gx, &gw);
  for (int s = 0; s < basis.segments(); ++s) {
    const double lo = basis.Breakpoint(s), h = basis.Breakpoint(s + 1) - lo;
    for (int g = 0; g < points; ++g) {
      CollocationNode node;
      node.xi = lo + gx[g] * h;
      node.weight = gw[g] * h;
      node.first = basis.Evaluate(node.xi, node.n0, node.n1, node.n2);
      nodes_.push_back(node);
    }
  }
}

double SignedCoulombRoot(double v, double eps, double* derivative) {
  // sign(v) sqrt(v tanh(v / eps)) = sqrt(eps) x sqrt(G(x)), G(x) = tanh(x) / x, x = v / eps.
  const double x = v / eps;
  double g, dg;
  if (std::abs(x) < 1e-4) {
    g = 1.0 - x * x / 3.0;
    dg = -2.0 * x / 3.0;
  } else {
    const double th = std::tanh(x);
    g = th / x;
    dg = (x * (1.0 - th * th) - th) / (x * x);
  }
  const double sg = std::sqrt(g);
  const double root_eps = std::sqrt(eps);
  if (derivative) *derivative = (sg + x * dg / (2.0 * sg)) / root_eps;
  return root_eps * x * sg;
}

void CoulombResidualPair(double v, double eps, double sigma, double residual[2],
                         double derivative[2], double* tanh_x) {
  if (sigma == 0.0) {
    residual[0] = SignedCoulombRoot(v, eps, &derivative[0]);
    residual[1] = 0.0;
    derivative[1] = 0.0;
    if (tanh_x) *tanh_x = std::tanh(v / eps);
    return;
  }
  const double root_eps = std::sqrt(eps);
  const double x = v / eps;
  const double th = std::tanh(x);
  if (tanh_x) *tanh_x = th;
  const double sech2 = 1.0 - th * th;
  const double g2 = kCoulombCurvature * kCoulombCurvature;
  const double h = x * th - sigma * x + kCoulombPairShift - g2 * th * th;
  const double dh = th + x * sech2 - sigma - 2.0 * g2 * th * sech2;
  const double root_h = std::sqrt(h);
  residual[0] = root_eps * root_h;
  derivative[0] = dh / (2.0 * root_eps * root_h);
  residual[1] = root_eps * kCoulombCurvature * th;
  derivative[1] = kCoulombCurvature * sech2 / root_eps;
}

CollocationCost::CollocationCost(const dynamics::Model& model, const Task& task,
                                 const CollocationNode& node, const std::vector<int>& slots,
                                 std::vector<LimitHinge> hinges, const double* mu, bool energy,
                                 bool compressed)
    : model_(model),
      node_(node),
      slots_(slots),
      hinges_(std::move(hinges)),
      mu_(mu),
      energy_(energy),
      compressed_(compressed),
      tf_(task.tf),
      data_(model) {
  const int n = model.nv();
  if (energy_) {
    for (int i = 0; i < n; ++i) {
      const dynamics::Actuator& act = model.actuators[i];
      const bool viscous = act.viscous_friction > 0.0, coulomb = act.coulomb_friction > 0.0;
      if (viscous) viscous_joints_.push_back(i);
      if (coulomb) coulomb_joints_.push_back(i);
      if (viscous || coulomb) {
        friction_joints_.push_back(i);
        viscous_of_.push_back(viscous ? static_cast<int>(viscous_joints_.size()) - 1 : -1);
        coulomb_of_.push_back(coulomb ? static_cast<int>(coulomb_joints_.size()) - 1 : -1);
      }
    }
  }
  const int nf = static_cast<int>(friction_joints_.size());
  if (!energy_) {
    energy_rows_ = 0;
  } else if (compressed_) {
    energy_rows_ = n + nf + (nf > 0 ? 1 : 0);
  } else {
    energy_rows_ = n + static_cast<int>(viscous_joints_.size() + 2 * coulomb_joints_.size());
  }
  needs_torque_ = energy_;
  for (const LimitHinge& h : hinges_) needs_torque_ |= h.kind == LimitKind::kTorque;
  set_num_residuals(energy_rows_ + static_cast<int>(hinges_.size()));
  for (size_t b = 0; b < slots.size(); ++b) mutable_parameter_block_sizes()->push_back(n);
  prior_q_.resize(n);
  prior_v_.resize(n);
  prior_a_.resize(n);
  sqrt_r_.resize(n);
  sqrt_fv_.resize(viscous_joints_.size());
  sqrt_fc_.resize(coulomb_joints_.size());
  coulomb_sigma_.resize(coulomb_joints_.size());
  q_.resize(n);
  v_.resize(n);
  a_.resize(n);
  gq_.resize(num_residuals(), n);
  gv_.resize(num_residuals(), n);
  ga_.resize(num_residuals(), n);
  dphi_.resize(2 * coulomb_joints_.size());
  friction_gain_.resize(nf);
  cost_by_torque_.resize(n);
  SetTask(task);
}

void CollocationCost::SetTask(const Task& task) {
  const int n = model_.nv();
  tf_ = task.tf;
  const double w = node_.weight * task.tf;
  CubicPrior(task.q0, task.qf, task.tf).Evaluate(node_.xi * task.tf, prior_q_, prior_v_, prior_a_);
  for (int i = 0; i < n; ++i) sqrt_r_(i) = std::sqrt(w * model_.actuators[i].r);
  for (size_t k = 0; k < viscous_joints_.size(); ++k) {
    sqrt_fv_(k) = std::sqrt(w * model_.actuators[viscous_joints_[k]].viscous_friction);
  }
  for (size_t k = 0; k < coulomb_joints_.size(); ++k) {
    const int i = coulomb_joints_[k];
    sqrt_fc_(k) = std::sqrt(w * model_.actuators[i].coulomb_friction);
    const double dq = task.qf(i) - task.q0(i);
    coulomb_sigma_(k) = dq > 0.0 ? 1.0 : (dq < 0.0 ? -1.0 : 0.0);
  }
}

bool CollocationCost::Evaluate(double const* const* parameters, double* residuals,
                               double** jacobians) const {
  if (jacobians != nullptr && skip_ != nullptr && skip_->skip()) {
    // The solve's last Jacobian, which nothing reads (FinalJacobianSkip): residuals alone.
    if (!Evaluate(parameters, residuals, nullptr)) return false;
    const std::vector<int32_t>& sizes = parameter_block_sizes();
    for (size_t b = 0; b < sizes.size(); ++b) {
      if (jacobians[b]) std::fill_n(jacobians[b], num_residuals() * sizes[b], 0.0);
    }
    return true;
  }
  FillState(parameters);
  if (needs_torque_) {
    if (jacobians) {
      dynamics::ComputeRneaDerivatives(model_, data_, q_, v_, a_);
    } else {
      dynamics::Rnea(model_, data_, q_, v_, a_);
    }
  }
  return EvaluateFromTorque(residuals, jacobians);
}

void CollocationCost::FillState(double const* const* parameters) const {
  const int n = model_.nv();
  const double inv_tf = 1.0 / tf_;
  const double inv_tf2 = inv_tf * inv_tf;
  // q, v and a at the node: the prior's plus the slots' coefficient columns (plain loops: n is
  // small, and Eigen's dynamic-size expressions cost more in set-up than in arithmetic here).
  double* q = q_.data();
  double* v = v_.data();
  double* a = a_.data();
  std::copy_n(prior_q_.data(), n, q);
  std::copy_n(prior_v_.data(), n, v);
  std::copy_n(prior_a_.data(), n, a);
  for (size_t b = 0; b < slots_.size(); ++b) {
    const double* c = parameters[b];
    const int k = slots_[b];
    const double w0 = node_.n0[k], w1 = node_.n1[k] * inv_tf, w2 = node_.n2[k] * inv_tf2;
    for (int i = 0; i < n; ++i) {
      q[i] += w0 * c[i];
      v[i] += w1 * c[i];
      a[i] += w2 * c[i];
    }
  }
}

bool CollocationCost::EvaluateFromTorque(double* residuals, double** jacobians) const {
  const int n = model_.nv();
  if (needs_torque_ && !data_.tau.allFinite()) return false;
  const int nv_rows = static_cast<int>(viscous_joints_.size());
  const int nc_rows = static_cast<int>(coulomb_joints_.size());
  // Hinge rows: residual sqrt(mu) max(0, g + lambda / mu); `hinge_on` marks the active ones.
  const double mu = mu_ ? *mu_ : 0.0;
  const double sqrt_mu = std::sqrt(mu);
  const int nh = static_cast<int>(hinges_.size());
  bool hinge_on[kMaxHingeRows];
  for (int h = 0; h < nh; ++h) {
    const LimitHinge& hinge = hinges_[h];
    const int i = hinge.joint;
    const double x = hinge.kind == LimitKind::kTorque     ? data_.tau(i)
                     : hinge.kind == LimitKind::kVelocity ? v_(i)
                                                          : q_(i);
    const double g = (hinge.sign * x - hinge.bound) / hinge.scale;
    const double shifted = g + *hinge.lambda / mu;
    hinge_on[h] = shifted > 0.0;
    residuals[energy_rows_ + h] = hinge_on[h] ? sqrt_mu * shifted : 0.0;
  }
  if (!energy_) {
    if (!jacobians) return true;
  } else {
    for (int i = 0; i < n; ++i) residuals[i] = sqrt_r_(i) * data_.tau(i);
    if (compressed_) {
      // d(cost)/d(u_i) of the rows linear in u_i (the torque row, torque hinges that are on),
      // for the Coulomb torque's curvature (EvaluateCompressedFriction).
      double* cost_by_torque = cost_by_torque_.data();
      for (int i = 0; i < n; ++i) cost_by_torque[i] = sqrt_r_(i) * residuals[i];
      for (int h = 0; h < nh; ++h) {
        const LimitHinge& hinge = hinges_[h];
        if (!hinge_on[h] || hinge.kind != LimitKind::kTorque) continue;
        cost_by_torque[hinge.joint] +=
            sqrt_mu * hinge.sign / hinge.scale * residuals[energy_rows_ + h];
      }
      EvaluateCompressedFriction(residuals + n);
    } else {
      for (int k = 0; k < nv_rows; ++k) residuals[n + k] = sqrt_fv_(k) * v_(viscous_joints_[k]);
      for (int k = 0; k < nc_rows; ++k) {
        const int i = coulomb_joints_[k];
        double r[2];
        CoulombResidualPair(v_(i), model_.actuators[i].coulomb_smoothing, coulomb_sigma_(k), r,
                            &dphi_(2 * k));
        residuals[n + nv_rows + 2 * k] = sqrt_fc_(k) * r[0];
        residuals[n + nv_rows + 2 * k + 1] = sqrt_fc_(k) * r[1];
      }
    }
    if (!jacobians) return true;
  }

  // The node's derivatives with respect to q, v and a, once; then each slot's block.
  const long size = static_cast<long>(num_residuals()) * n;
  std::fill_n(gq_.data(), size, 0.0);
  std::fill_n(gv_.data(), size, 0.0);
  std::fill_n(ga_.data(), size, 0.0);
  if (energy_) {
    for (int i = 0; i < n; ++i) {
      const double r = sqrt_r_(i);
      for (int j = 0; j < n; ++j) {
        gq_(i, j) = r * data_.dtau_dq(i, j);
        gv_(i, j) = r * data_.dtau_dv(i, j);
        ga_(i, j) = r * data_.M(i, j);
      }
    }
    if (compressed_) {
      for (size_t f = 0; f < friction_joints_.size(); ++f) {
        gv_(n + static_cast<int>(f), friction_joints_[f]) = friction_gain_(f);
      }
    } else {
      for (int r = 0; r < nv_rows; ++r) gv_(n + r, viscous_joints_[r]) = sqrt_fv_(r);
      for (int r = 0; r < nc_rows; ++r) {
        gv_(n + nv_rows + 2 * r, coulomb_joints_[r]) = sqrt_fc_(r) * dphi_(2 * r);
        gv_(n + nv_rows + 2 * r + 1, coulomb_joints_[r]) = sqrt_fc_(r) * dphi_(2 * r + 1);
      }
    }
  }
  for (int h = 0; h < nh; ++h) {
    if (!hinge_on[h]) continue;
    const LimitHinge& hinge = hinges_[h];
    const double f = sqrt_mu * hinge.sign / hinge.scale;
    const int row = energy_rows_ + h;
    switch (hinge.kind) {
      case LimitKind::kTorque:
        gq_.row(row) = f * data_.dtau_dq.row(hinge.joint);
        gv_.row(row) = f * data_.dtau_dv.row(hinge.joint);
        ga_.row(row) = f * data_.M.row(hinge.joint);
        break;
      case LimitKind::kVelocity:
        gv_(row, hinge.joint) = f;
        break;
      case LimitKind::kPosition:
        gq_(row, hinge.joint) = f;
        break;
    }
  }
  const double* gq = gq_.data();
  const double* gv = gv_.data();
  const double* ga = ga_.data();
  const double inv_tf = 1.0 / tf_;
  const double inv_tf2 = inv_tf * inv_tf;
  for (size_t b = 0; b < slots_.size(); ++b) {
    double* jac = jacobians[b];
    if (!jac) continue;
    const int k = slots_[b];
    const double dq = node_.n0[k], dv = node_.n1[k] * inv_tf, da = node_.n2[k] * inv_tf2;
    for (long e = 0; e < size; ++e) jac[e] = dq * gq[e] + dv * gv[e] + da * ga[e];
  }
  return true;
}

void CollocationCost::EvaluateCompressedFriction(double* rows) const {
  // Per friction joint: the rows r_l with d r_l / d v_i = d_l, folded into one row (rho, G).
  double remainder2 = 0.0;
  const int nf = static_cast<int>(friction_joints_.size());
  for (int f = 0; f < nf; ++f) {
    const int i = friction_joints_[f];
    double r2 = 0.0, rd = 0.0, d2 = 0.0;
    if (viscous_of_[f] >= 0) {
      const double s = sqrt_fv_(viscous_of_[f]);
      const double r = s * v_(i);
      r2 += r * r;
      rd += r * s;
      d2 += s * s;
    }
    double th = 0.0;  // tanh(v_i / eps), from the pair
    if (coulomb_of_[f] >= 0) {
      const int k = coulomb_of_[f];
      double r[2], d[2];
      CoulombResidualPair(v_(i), model_.actuators[i].coulomb_smoothing, coulomb_sigma_(k), r, d,
                          &th);
      const double s = sqrt_fc_(k);
      for (int l = 0; l < 2; ++l) {
        r2 += s * s * r[l] * r[l];
        rd += s * s * r[l] * d[l];
        d2 += s * s * d[l] * d[l];
      }
    }
    if (coulomb_of_[f] >= 0) {
      // The exact curvature of the joint's friction energy where it can be represented:
      //     H = s_v^2 + s_c^2 f''(x) / (2 eps),   f(x) = x tanh x,
      // but at least (sum r d)^2 / sum r^2 (so that rho^2 <= sum r^2).
      const int k = coulomb_of_[f];
      const double eps = model_.actuators[i].coulomb_smoothing;
      const double x = v_(i) / eps, sech2 = 1.0 - th * th;
      double h = sqrt_fc_(k) * sqrt_fc_(k) * sech2 * (1.0 - x * th) / eps;
      if (viscous_of_[f] >= 0) h += sqrt_fv_(viscous_of_[f]) * sqrt_fv_(viscous_of_[f]);
      // The torque rows' curvature along v_i that Gauss-Newton leaves out: u_i contains
      // f_c tanh(v_i / eps), so their cost has the second derivative
      //     (d cost / d u_i) f_c tanh''(x) / eps^2,   tanh'' = -2 tanh sech^2,
      // in the direction a = dv_i/dc, the direction of this row. Large inside the transition
      // (it scales with u_i / f_c) and of either sign.
      h += cost_by_torque_(i) * model_.actuators[i].coulomb_friction * (-2.0 * th * sech2) /
           (eps * eps);
      d2 = std::max(h, r2 > 0.0 ? rd * rd / r2 : 0.0);
    }
    const double g = std::sqrt(d2);
    const double rho = g > 0.0 ? rd / g : 0.0;
    friction_gain_(f) = g;
    rows[f] = rho;
    remainder2 += r2 - rho * rho;
  }
  if (nf == 0) return;
  if (fold_remainder_) {
    remainder2_ = std::max(0.0, remainder2);
  } else {
    rows[nf] = std::sqrt(std::max(0.0, remainder2));
  }
}

bool CollocationCost::FoldRemainderOut() {
  if (fold_remainder_) return true;
  if (!energy_ || !compressed_ || friction_joints_.empty()) return false;
  fold_remainder_ = true;
  --energy_rows_;
  set_num_residuals(energy_rows_ + static_cast<int>(hinges_.size()));
  return true;
}

StackedCost::StackedCost(std::vector<std::unique_ptr<CollocationCost>> parts)
    : parts_(std::move(parts)) {
  assert(!parts_.empty());
  *mutable_parameter_block_sizes() = parts_.front()->parameter_block_sizes();
  // A node's blocks are basis slots in its support: at most degree + 1.
  assert(parameter_block_sizes().size() <= BSplineBasis::kMaxDegree + 1);
  int rows = 0;
  for (const auto& part : parts_) {
    assert(part->parameter_block_sizes() == parameter_block_sizes());
    remainder_ |= part->FoldRemainderOut();
    rows += part->num_residuals();
  }
  set_num_residuals(rows + (remainder_ ? 1 : 0));
  batched_ = parts_.size() > 1;
  for (const auto& part : parts_) batched_ &= part->needs_torque_;
  if (batched_) {
    const dynamics::Model& model = parts_.front()->model_;
    rnea_ = std::make_unique<dynamics::RneaBatch>(model);
    const int n = model.nv(), m = static_cast<int>(parts_.size());
    q_.resize(n, m);
    v_.resize(n, m);
    a_.resize(n, m);
    tau_.resize(n, m);
  }
}

bool StackedCost::Evaluate(double const* const* parameters, double* residuals,
                           double** jacobians) const {
  // A block's Jacobian is row-major (rows x size): a part's rows are a contiguous slice.
  const std::vector<int32_t>& sizes = parameter_block_sizes();
  const int blocks = static_cast<int>(sizes.size());
  double* slice[BSplineBasis::kMaxDegree + 1];
  double** part_jacobians = jacobians ? slice : nullptr;
  int row = 0;
  double remainder2 = 0.0;
  if (!jacobians && batched_) {
    // Residuals alone: every part's state, their torques in one batch, then each part's rows.
    const int n = static_cast<int>(q_.rows()), m = static_cast<int>(parts_.size());
    for (int k = 0; k < m; ++k) {
      const CollocationCost& part = *parts_[k];
      part.FillState(parameters);
      q_.col(k) = part.q_;
      v_.col(k) = part.v_;
      a_.col(k) = part.a_;
    }
    CollocationCost& first = *parts_.front();
    rnea_->Compute(m, q_.data(), v_.data(), a_.data(), n, tau_.data(), nullptr, n, &first.data_);
    for (int k = 0; k < m; ++k) {
      const CollocationCost& part = *parts_[k];
      part.data_.tau = tau_.col(k);
      if (!part.EvaluateFromTorque(residuals + row, nullptr)) return false;
      row += part.num_residuals();
      remainder2 += part.remainder2();
    }
    if (remainder_) residuals[row] = std::sqrt(remainder2);
    return true;
  }
  for (const auto& part : parts_) {
    if (jacobians) {
      for (int b = 0; b < blocks; ++b) {
        part_jacobians[b] = jacobians[b] ? jacobians[b] + row * sizes[b] : nullptr;
      }
    }
    if (!part->Evaluate(parameters, residuals + row, part_jacobians)) return false;
    row += part->num_residuals();
    remainder2 += part->remainder2();
  }
  if (remainder_) {
    residuals[row] = std::sqrt(remainder2);
    if (jacobians) {
      for (int b = 0; b < blocks; ++b) {
        if (jacobians[b]) std::fill_n(jacobians[b] + row * sizes[b], sizes[b], 0.0);
      }
    }
  }
  return true;
}

}  // namespace ecotraj::ocp
