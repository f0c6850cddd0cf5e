// Mutable workspace of the rigid-body algorithms, created from a Model and reused across calls.
// Nothing in it is allocated after construction: every algorithm writes into these buffers.
//
// Spatial vectors are 6-vectors in the root frame, in Featherstone's convention: a motion
// [omega; v_O] (angular velocity; linear velocity of the body point at the root origin) and a
// force [n_O; f] (moment about the root origin; force). Spatial inertias are 6x6 about the origin.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "ecotraj/dynamics/model.h"

namespace ecotraj::dynamics {

/// a x b of two 3-vectors (any expressions), written out: Eigen's cross of block expressions is
/// not always inlined, and these run in every inner loop of the rigid-body algorithms.
template <typename A, typename B>
EIGEN_ALWAYS_INLINE Eigen::Matrix<typename A::Scalar, 3, 1> Cross3(const Eigen::MatrixBase<A>& a,
                                                                   const Eigen::MatrixBase<B>& b) {
  using S = typename A::Scalar;
  const S a0 = a.coeff(0), a1 = a.coeff(1), a2 = a.coeff(2);
  const S b0 = b.coeff(0), b1 = b.coeff(1), b2 = b.coeff(2);
  return Eigen::Matrix<S, 3, 1>(a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0);
}

/// Spatial inertia about the root origin in compact form: mass m, first moment h = m c, and
/// rotational inertia I_O about the origin. As a 6x6 matrix [[I_O, h x], [-h x, m 1]].
template <typename T>
struct SpatialInertiaTpl {
  using Vector3 = Eigen::Matrix<T, 3, 1>;
  using Matrix3 = Eigen::Matrix<T, 3, 3>;
  using Vector6 = Eigen::Matrix<T, 6, 1>;
  T mass = T(0);
  Vector3 h = Vector3::Zero();
  Matrix3 rotational = Matrix3::Zero();

  /// Momentum I m of a motion m = [omega; v]: [I_O omega + h x v; m v - h x omega].
  EIGEN_ALWAYS_INLINE Vector6 Apply(const Vector6& m) const {
    Vector6 out;
    const auto w = m.template head<3>();
    const auto v = m.template tail<3>();
    out.template head<3>() = rotational * w + Cross3(h, v);
    out.template tail<3>() = mass * v - Cross3(h, w);
    return out;
  }
  SpatialInertiaTpl& operator+=(const SpatialInertiaTpl& o) {
    mass += o.mass;
    h += o.h;
    rotational += o.rotational;
    return *this;
  }
};

template <typename T>
struct DataTpl {
  using Scalar = T;
  using Vector3 = Eigen::Matrix<T, 3, 1>;
  using Matrix3 = Eigen::Matrix<T, 3, 3>;
  using Vector6 = Eigen::Matrix<T, 6, 1>;
  using Matrix6 = Eigen::Matrix<T, 6, 6>;
  using VectorX = Eigen::Matrix<T, Eigen::Dynamic, 1>;
  using MatrixX = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

  explicit DataTpl(const Model& model);

  int nv = 0;

  // Kinematics (ForwardKinematics), per joint i, in the root frame.
  std::vector<Matrix3> rotation;        ///< orientation of joint frame i
  std::vector<Vector3> translation;     ///< origin of joint frame i, m
  std::vector<Vector6> S;               ///< joint motion axis (unit twist)
  std::vector<Matrix3> local_rotation;  ///< Rnea: rotation from the parent's frame into frame i

  // Cached from the model at construction (make a new Data after changing the model's geometry or
  // inertias): body inertias about their joint origin, and the joint axes when they are
  // coordinate axes (the usual URDF case, taken by a faster path).
  std::vector<SpatialInertiaTpl<double>> local_inertia;
  std::vector<int> axis_index;    ///< k when the axis is +-e_k, else -1
  std::vector<double> axis_sign;  ///< +1 or -1 for a coordinate axis

  // Inverse dynamics. Rnea leaves v, a and f in joint frame i (local frames); the world-frame
  // pass of ComputeRneaDerivatives and ForwardDynamics leaves them in the root frame.
  std::vector<Vector6> v;      ///< spatial velocity of body i
  std::vector<Vector6> a;      ///< spatial acceleration of body i, gravity included as -g
  std::vector<Vector6> S_dot;  ///< time derivative of S_i = v_i x S_i
  std::vector<SpatialInertiaTpl<T>> inertia;  ///< spatial inertia of body i
  std::vector<Vector6> f;  ///< after the backward pass: total force on the subtree of i
  VectorX tau_rigid_body;  ///< RNEA without friction (reflected rotor inertia included)
  VectorX tau_friction;    ///< f_v v + f_c tanh(v / eps)
  VectorX tau;             ///< their sum

  // Derivatives (ComputeRneaDerivatives) and mass matrix (ComputeMassMatrix).
  std::vector<SpatialInertiaTpl<T>> composite_inertia;  ///< IC_i: sum over the subtree of i
  std::vector<Matrix6> composite_b;                     ///< BC_i, see rnea_derivatives.h
  std::vector<Vector6> composite_gamma;                 ///< IC_i S_i
  std::vector<Vector6> composite_beta;                  ///< BC_i^T S_i
  MatrixX dtau_dq;                                      ///< d tau / d q
  MatrixX dtau_dv;                                      ///< d tau / d v (friction included)
  MatrixX M;  ///< d tau / d a = mass matrix (rotor inertia included)

  // Forward dynamics (ForwardDynamics).
  VectorX ddq;  ///< joint accelerations
  Eigen::LLT<MatrixX> mass_llt;
};

using Data = DataTpl<double>;

template <typename T>
DataTpl<T>::DataTpl(const Model& model) : nv(model.nv()) {
  const size_t n = static_cast<size_t>(nv);
  rotation.assign(n, Matrix3::Identity());
  translation.assign(n, Vector3::Zero());
  S.assign(n, Vector6::Zero());
  local_rotation.assign(n, Matrix3::Identity());
  local_inertia.resize(n);
  axis_index.assign(n, -1);
  axis_sign.assign(n, 1.0);
  for (size_t i = 0; i < n; ++i) {
    const BodyInertia& b = model.bodies[i];
    local_inertia[i].mass = b.mass;
    local_inertia[i].h = b.mass * b.com;
    local_inertia[i].rotational =
        b.inertia +
        b.mass * (b.com.squaredNorm() * Eigen::Matrix3d::Identity() - b.com * b.com.transpose());
    const Eigen::Vector3d& axis = model.joint_axis[i];
    for (int k = 0; k < 3; ++k) {
      if (axis((k + 1) % 3) == 0.0 && axis((k + 2) % 3) == 0.0 && std::abs(axis(k)) == 1.0) {
        axis_index[i] = k;
        axis_sign[i] = axis(k) > 0.0 ? 1.0 : -1.0;
      }
    }
  }
  v.assign(n, Vector6::Zero());
  a.assign(n, Vector6::Zero());
  S_dot.assign(n, Vector6::Zero());
  inertia.assign(n, SpatialInertiaTpl<T>());
  f.assign(n, Vector6::Zero());
  tau_rigid_body = VectorX::Zero(nv);
  tau_friction = VectorX::Zero(nv);
  tau = VectorX::Zero(nv);
  composite_inertia.assign(n, SpatialInertiaTpl<T>());
  composite_b.assign(n, Matrix6::Zero());
  composite_gamma.assign(n, Vector6::Zero());
  composite_beta.assign(n, Vector6::Zero());
  dtau_dq = MatrixX::Zero(nv, nv);
  dtau_dv = MatrixX::Zero(nv, nv);
  M = MatrixX::Zero(nv, nv);
  ddq = VectorX::Zero(nv);
  // compute() (not LLT(nv)): a factorisation whose info is set, so copying or moving the data
  // never reads an uninitialised enum.
  mass_llt.compute(MatrixX::Identity(nv, nv));
}

}  // namespace ecotraj::dynamics
