#include "ecotraj/ocp/ipopt/transcription.h"

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>

#include "ecotraj/dynamics/power.h"
#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/rnea_derivatives.h"
#include "ecotraj/ocp/bspline.h"
#include "ecotraj/ocp/prior.h"

namespace ecotraj::ocp::ipopt_detail {
namespace {

// d2/dv2 of v tau_f(v) = f_v v^2 + f_c v tanh(v / eps):
// 2 f_v + f_c (2 / eps) sech^2(s) (1 - s tanh(s)), s = v / eps.
double FrictionWorkCurvature(const dynamics::Actuator& act, double v) {
  double c = 2.0 * act.viscous_friction;
  if (act.coulomb_friction > 0.0) {
    const double s = v / act.coulomb_smoothing, th = std::tanh(s);
    c += act.coulomb_friction * (2.0 / act.coulomb_smoothing) * (1.0 - th * th) * (1.0 - s * th);
  }
  return c;
}

// d/dv of v tau_f(v).
double FrictionWorkSlope(const dynamics::Actuator& act, double v) {
  return act.FrictionTorque(v) + v * act.FrictionTorqueDerivative(v);
}

}  // namespace

Transcription::Transcription(const dynamics::Model& model, const Task& task, int intervals,
                             bool limits, double hessian_step, bool work_identity, double grading)
    : model_(model),
      task_(task),
      n_(model.nv()),
      intervals_(intervals),
      grading_(grading),
      t_(intervals + 1),
      h_(intervals),
      limits_(limits),
      effort_scale_(model.nv(), 1.0),
      velocity_scale_(model.nv(), 1.0),
      position_margin_(model.nv(), 0.0),
      hessian_step_(hessian_step),
      work_identity_(work_identity),
      data_(model),
      q_(model.nv()),
      v_(model.nv()),
      a_(model.nv()),
      grad_plus_(3 * model.nv(), 1),
      grad_minus_(3 * model.nv(), 1),
      g_fd_(3 * model.nv(), 2 * model.nv()) {
  const int n = n_;
  const BSplineBasis basis(3, intervals_, grading_);
  for (int k = 0; k <= intervals_; ++k) t_[k] = task_.tf * basis.Breakpoint(k);
  t_[0] = 0.0;
  t_[intervals_] = task_.tf;
  for (int k = 0; k < intervals_; ++k) h_[k] = t_[k + 1] - t_[k];
  delta_potential_ = dynamics::PotentialEnergy(model_, data_, task_.qf) -
                     dynamics::PotentialEnergy(model_, data_, task_.q0);
  // Dynamics rows: -dtau/dq, -dtau/dv, -M (dense n x n blocks) and the identity on u.
  for (int k = 0; k <= intervals_; ++k) {
    for (int i = 0; i < n; ++i) {
      const int row = n * k + i;
      for (int j = 0; j < n; ++j) jac_rows_.push_back(row), jac_cols_.push_back(Q(k, j));
      for (int j = 0; j < n; ++j) jac_rows_.push_back(row), jac_cols_.push_back(V(k, j));
      for (int j = 0; j < n; ++j) jac_rows_.push_back(row), jac_cols_.push_back(A(k, j));
      jac_rows_.push_back(row), jac_cols_.push_back(U(k, i));
    }
  }
  // Integration rows (linear, constant values).
  const int base = n * (intervals_ + 1);
  auto linear = [&](int row, int col, double value) {
    jac_rows_.push_back(row);
    jac_cols_.push_back(col);
    jac_linear_.push_back(value);
  };
  for (int k = 0; k < intervals_; ++k) {
    for (int i = 0; i < n; ++i) {
      const int vel = base + 2 * n * k + i, pos = vel + n;
      const double h = h_[k];
      linear(vel, V(k, i), -1.0 / h);
      linear(vel, V(k + 1, i), 1.0 / h);
      linear(vel, A(k, i), -0.5);
      linear(vel, A(k + 1, i), -0.5);
      linear(pos, Q(k, i), -1.0 / h);
      linear(pos, Q(k + 1, i), 1.0 / h);
      linear(pos, V(k, i), -0.5);
      linear(pos, V(k + 1, i), -0.5);
      linear(pos, A(k, i), -h / 12.0);
      linear(pos, A(k + 1, i), h / 12.0);
    }
  }
  // Hessian, per node (local index l = 0..4n-1 in the order q, v, a, u), lower triangle:
  // (q, v) x (q, v) with c <= r, a x (q, v), then u_i x v_i and u_i x u_i.
  for (int k = 0; k <= intervals_; ++k) {
    const int b = 4 * n * k;
    for (int r = 0; r < 3 * n; ++r) {
      const int last = r < 2 * n ? r : 2 * n - 1;
      for (int c = 0; c <= last; ++c) hess_rows_.push_back(b + r), hess_cols_.push_back(b + c);
    }
    for (int i = 0; i < n; ++i) {
      hess_rows_.push_back(U(k, i)), hess_cols_.push_back(V(k, i));
      hess_rows_.push_back(U(k, i)), hess_cols_.push_back(U(k, i));
    }
  }
  // Simpson's midpoint friction terms couple (v_k, a_k, v_k+1, a_k+1) of one joint (duplicate
  // entries are summed).
  for (int k = 0; k < intervals_; ++k) {
    for (int i = 0; i < n; ++i) {
      const int idx[4] = {V(k, i), A(k, i), V(k + 1, i), A(k + 1, i)};  // increasing
      for (int r = 0; r < 4; ++r) {
        for (int q = 0; q <= r; ++q) hess_rows_.push_back(idx[r]), hess_cols_.push_back(idx[q]);
      }
    }
  }
}

void Transcription::Bounds(double* xl, double* xu, double* gl, double* gu) const {
  for (int k = 0; k <= intervals_; ++k) {
    for (int i = 0; i < n_; ++i) {
      const dynamics::JointLimits& l = model_.limits[i];
      xl[Q(k, i)] = limits_ && l.has_lower() ? l.lower + position_margin_[i] : -kInfiniteBound;
      xu[Q(k, i)] = limits_ && l.has_upper() ? l.upper - position_margin_[i] : kInfiniteBound;
      const double vmax =
          limits_ && l.has_velocity() ? velocity_scale_[i] * l.velocity : kInfiniteBound;
      xl[V(k, i)] = -vmax;
      xu[V(k, i)] = vmax;
      xl[A(k, i)] = -kInfiniteBound;
      xu[A(k, i)] = kInfiniteBound;
      const double umax = limits_ && l.has_effort() ? effort_scale_[i] * l.effort : kInfiniteBound;
      xl[U(k, i)] = -umax;
      xu[U(k, i)] = umax;
    }
  }
  for (int i = 0; i < n_; ++i) {
    xl[Q(0, i)] = xu[Q(0, i)] = task_.q0(i);
    xl[Q(intervals_, i)] = xu[Q(intervals_, i)] = task_.qf(i);
    xl[V(0, i)] = xu[V(0, i)] = 0.0;
    xl[V(intervals_, i)] = xu[V(intervals_, i)] = 0.0;
  }
  std::fill(gl, gl + num_constraints(), 0.0);
  std::fill(gu, gu + num_constraints(), 0.0);
}

void Transcription::TightenLimit(int joint, LimitKind kind, double margin) {
  switch (kind) {
    case LimitKind::kTorque:
      effort_scale_[joint] *= 1.0 - margin;
      break;
    case LimitKind::kVelocity:
      velocity_scale_[joint] *= 1.0 - margin;
      break;
    case LimitKind::kPosition:
      position_margin_[joint] += margin;
      break;
  }
}

bool Transcription::Objective(const double* x, double* f) const {
  double sum = work_identity_ ? delta_potential_ : 0.0;
  for (int k = 0; k <= intervals_; ++k) {
    const Eigen::Map<const Eigen::VectorXd> v(x + V(k, 0), n_), u(x + U(k, 0), n_);
    const dynamics::Power p = dynamics::ElectricalPower<double>(model_, v, u);
    sum += Weight(k) * (work_identity_ ? p.joule : p.total());
  }
  if (work_identity_) {
    // Friction work v.tau_f(v) by Simpson's rule, v(t_k + h/2) from the cubic in closed form.
    for (int k = 0; k < intervals_; ++k) {
      for (int i = 0; i < n_; ++i) {
        const dynamics::Actuator& act = model_.actuators[i];
        const double v0 = x[V(k, i)], v1 = x[V(k + 1, i)];
        const double vm = MidVelocity(k, v0, v1, x[A(k, i)], x[A(k + 1, i)]);
        sum += h_[k] / 6.0 *
               (v0 * act.FrictionTorque(v0) + 4.0 * vm * act.FrictionTorque(vm) +
                v1 * act.FrictionTorque(v1));
      }
    }
  }
  *f = sum;
  return std::isfinite(sum);
}

void Transcription::Gradient(const double* x, double* grad) const {
  std::fill(grad, grad + num_variables(), 0.0);
  for (int k = 0; k <= intervals_; ++k) {
    const double w = Weight(k);
    for (int i = 0; i < n_; ++i) {
      // dP/du = 2 r u + v, dP/dv = u.
      const double v = x[V(k, i)], u = x[U(k, i)];
      const dynamics::Actuator& act = model_.actuators[i];
      if (work_identity_) {
        grad[U(k, i)] = w * 2.0 * act.r * u;
        grad[V(k, i)] = SimpsonNodeWeight(k) * FrictionWorkSlope(act, v);
      } else {
        grad[U(k, i)] = w * (2.0 * act.r * u + v);
        grad[V(k, i)] = w * u;
      }
    }
  }
  if (!work_identity_) return;
  for (int k = 0; k < intervals_; ++k) {
    for (int i = 0; i < n_; ++i) {
      const double h = h_[k];
      const double vm = MidVelocity(k, x[V(k, i)], x[V(k + 1, i)], x[A(k, i)], x[A(k + 1, i)]);
      const double g = 4.0 * h / 6.0 * FrictionWorkSlope(model_.actuators[i], vm);
      grad[V(k, i)] += 0.5 * g;
      grad[V(k + 1, i)] += 0.5 * g;
      grad[A(k, i)] += h / 8.0 * g;
      grad[A(k + 1, i)] -= h / 8.0 * g;
    }
  }
}

bool Transcription::Constraints(const double* x, double* g) {
  const int n = n_;
  for (int k = 0; k <= intervals_; ++k) {
    q_ = Eigen::Map<const Eigen::VectorXd>(x + Q(k, 0), n);
    v_ = Eigen::Map<const Eigen::VectorXd>(x + V(k, 0), n);
    a_ = Eigen::Map<const Eigen::VectorXd>(x + A(k, 0), n);
    const Eigen::VectorXd& tau = dynamics::Rnea(model_, data_, q_, v_, a_);
    for (int i = 0; i < n; ++i) g[n * k + i] = x[U(k, i)] - tau(i);
  }
  const int base = n * (intervals_ + 1);
  for (int k = 0; k < intervals_; ++k) {
    for (int i = 0; i < n; ++i) {
      const double q0 = x[Q(k, i)], q1 = x[Q(k + 1, i)], v0 = x[V(k, i)], v1 = x[V(k + 1, i)];
      const double a0 = x[A(k, i)], a1 = x[A(k + 1, i)];
      const double h = h_[k];
      g[base + 2 * n * k + i] = (v1 - v0) / h - 0.5 * (a0 + a1);
      g[base + 2 * n * k + n + i] = (q1 - q0) / h - 0.5 * (v0 + v1) - h * (a0 - a1) / 12.0;
    }
  }
  for (int c = 0; c < num_constraints(); ++c) {
    if (!std::isfinite(g[c])) return false;
  }
  return true;
}

bool Transcription::JacobianValues(const double* x, double* values) {
  const int n = n_;
  int e = 0;
  for (int k = 0; k <= intervals_; ++k) {
    q_ = Eigen::Map<const Eigen::VectorXd>(x + Q(k, 0), n);
    v_ = Eigen::Map<const Eigen::VectorXd>(x + V(k, 0), n);
    a_ = Eigen::Map<const Eigen::VectorXd>(x + A(k, 0), n);
    dynamics::ComputeRneaDerivatives(model_, data_, q_, v_, a_);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) values[e++] = -data_.dtau_dq(i, j);
      for (int j = 0; j < n; ++j) values[e++] = -data_.dtau_dv(i, j);
      for (int j = 0; j < n; ++j) values[e++] = -data_.M(i, j);
      values[e++] = 1.0;
    }
  }
  bool finite = true;
  for (int d = 0; d < e; ++d) finite = finite && std::isfinite(values[d]);
  std::copy(jac_linear_.begin(), jac_linear_.end(), values + e);
  return finite;
}

bool Transcription::HessianValues(const double* x, double sigma, const double* lambda,
                                  double* values) {
  const int n = n_;
  int e = 0;
  // grad (lambda^T ID) = [dtau_dq^T lambda; dtau_dv^T lambda; M^T lambda] at (q_, v_, a_).
  auto gradient = [&](const Eigen::Map<const Eigen::VectorXd>& lam, Eigen::MatrixXd* out) {
    dynamics::ComputeRneaDerivatives(model_, data_, q_, v_, a_);
    out->block(0, 0, n, 1).noalias() = data_.dtau_dq.transpose() * lam;
    out->block(n, 0, n, 1).noalias() = data_.dtau_dv.transpose() * lam;
    out->block(2 * n, 0, n, 1).noalias() = data_.M.transpose() * lam;
  };
  for (int k = 0; k <= intervals_; ++k) {
    const Eigen::Map<const Eigen::VectorXd> lam(lambda + n * k, n);
    q_ = Eigen::Map<const Eigen::VectorXd>(x + Q(k, 0), n);
    v_ = Eigen::Map<const Eigen::VectorXd>(x + V(k, 0), n);
    a_ = Eigen::Map<const Eigen::VectorXd>(x + A(k, 0), n);
    if (lam.cwiseAbs().maxCoeff() > 0.0) {
      for (int c = 0; c < 2 * n; ++c) {
        double& xc = c < n ? q_(c) : v_(c - n);
        const double x0 = xc, delta = hessian_step_ * std::max(1.0, std::abs(x0));
        xc = x0 + delta;
        gradient(lam, &grad_plus_);
        xc = x0 - delta;
        gradient(lam, &grad_minus_);
        xc = x0;
        g_fd_.col(c) = (grad_plus_ - grad_minus_) / (2.0 * delta);
      }
    } else {
      g_fd_.setZero();
    }
    // The constraint is u - ID: its Hessian is minus that of lambda^T ID.
    const double w = sigma * Weight(k);
    for (int r = 0; r < 3 * n; ++r) {
      if (r < 2 * n) {
        for (int c = 0; c <= r; ++c) {
          double value = -0.5 * (g_fd_(r, c) + g_fd_(c, r));
          if (work_identity_ && r == c && r >= n) {
            value += sigma * SimpsonNodeWeight(k) *
                     FrictionWorkCurvature(model_.actuators[r - n], x[V(k, r - n)]);
          }
          values[e++] = value;
        }
      } else {
        for (int c = 0; c < 2 * n; ++c) values[e++] = -g_fd_(r, c);
      }
    }
    for (int i = 0; i < n; ++i) {
      values[e++] = work_identity_ ? 0.0 : w;         // d2 f / du dv
      values[e++] = 2.0 * w * model_.actuators[i].r;  // d2 f / du2
    }
  }
  // Simpson's midpoint terms: 4 h / 6 phi''(v_mid) c c^T over (v_k, a_k, v_k+1, a_k+1).
  for (int k = 0; k < intervals_; ++k) {
    for (int i = 0; i < n; ++i) {
      const double h = h_[k];
      const double vm = MidVelocity(k, x[V(k, i)], x[V(k + 1, i)], x[A(k, i)], x[A(k + 1, i)]);
      const double s = work_identity_
                           ? sigma * 4.0 * h / 6.0 * FrictionWorkCurvature(model_.actuators[i], vm)
                           : 0.0;
      const double c[4] = {0.5, h / 8.0, 0.5, -h / 8.0};
      for (int r = 0; r < 4; ++r) {
        for (int q = 0; q <= r; ++q) values[e++] = s * c[r] * c[q];
      }
    }
  }
  for (int d = 0; d < e; ++d) {
    if (!std::isfinite(values[d])) return false;
  }
  return true;
}

std::vector<double> Transcription::Sample(const Trajectory& trajectory) {
  std::vector<double> x(num_variables(), 0.0);
  for (int k = 0; k <= intervals_; ++k) {
    trajectory.Evaluate(t_[k], q_, v_, a_);
    if (k == 0) q_ = task_.q0, v_.setZero();
    if (k == intervals_) q_ = task_.qf, v_.setZero();
    const Eigen::VectorXd& tau = dynamics::Rnea(model_, data_, q_, v_, a_);
    for (int i = 0; i < n_; ++i) {
      x[Q(k, i)] = q_(i);
      x[V(k, i)] = v_(i);
      x[A(k, i)] = a_(i);
      x[U(k, i)] = tau(i);
    }
  }
  return x;
}

std::shared_ptr<ResidualSplineTrajectory> Transcription::ToTrajectory(const double* x) const {
  auto trajectory = std::make_shared<ResidualSplineTrajectory>(task_, 3, intervals_, grading_);
  const BSplineBasis& basis = trajectory->basis();
  const int free = trajectory->num_free();  // intervals - 1: the interior knots
  // Interpolation at the interior knots xi_k = k / N of the residual q_k - p(t_k); the clamped
  // ends (r = r' = 0) are built into the basis, so the cubic spline is unique.
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::MatrixXd rhs(free, n_);
  const CubicPrior prior(task_.q0, task_.qf, task_.tf);
  Eigen::VectorXd pq(n_), pv(n_), pa(n_);
  double values[BSplineBasis::kMaxDegree + 1];
  for (int k = 1; k < intervals_; ++k) {
    const double xi = basis.Breakpoint(k);
    const int first = basis.Evaluate(xi, values, nullptr, nullptr);
    for (int m = 0; m <= 3; ++m) {
      const int j = first + m;
      if (j >= 2 && j <= free + 1 && values[m] != 0.0) {
        entries.emplace_back(k - 1, j - 2, values[m]);
      }
    }
    prior.Evaluate(xi * task_.tf, pq, pv, pa);
    for (int i = 0; i < n_; ++i) rhs(k - 1, i) = x[Q(k, i)] - pq(i);
  }
  Eigen::SparseMatrix<double> b(free, free);
  b.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(b);
  const Eigen::MatrixXd c = lu.solve(rhs);
  trajectory->SetFreeCoefficients(c.transpose());
  return trajectory;
}

}  // namespace ecotraj::ocp::ipopt_detail
