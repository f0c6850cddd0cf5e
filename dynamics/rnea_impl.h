// Template definitions of dynamics/rnea.h and dynamics/rnea_derivatives.h. Include this file only
// to instantiate the algorithms for a scalar other than double (e.g. ceres::Jet in tests).
#pragma once

#include <cassert>
#include <cmath>

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/rnea_derivatives.h"

namespace ecotraj::dynamics {
namespace internal {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template <typename T>
using Vec6 = Eigen::Matrix<T, 6, 1>;
template <typename T>
using Mat6 = Eigen::Matrix<T, 6, 6>;

template <typename T>
EIGEN_ALWAYS_INLINE Mat3<T> Skew(const Vec3<T>& w) {
  Mat3<T> k;
  k << T(0), -w(2), w(1), w(2), T(0), -w(0), -w(1), w(0), T(0);
  return k;
}

/// Motion cross product m1 x m2.
template <typename T>
EIGEN_ALWAYS_INLINE Vec6<T> CrossMotion(const Vec6<T>& m1, const Vec6<T>& m2) {
  Vec6<T> out;
  out.template head<3>() = Cross3(m1.template head<3>(), m2.template head<3>());
  out.template tail<3>() = Cross3(m1.template head<3>(), m2.template tail<3>()) +
                           Cross3(m1.template tail<3>(), m2.template head<3>());
  return out;
}

/// Force cross product m x* f.
template <typename T>
EIGEN_ALWAYS_INLINE Vec6<T> CrossForce(const Vec6<T>& m, const Vec6<T>& f) {
  Vec6<T> out;
  out.template head<3>() = Cross3(m.template head<3>(), f.template head<3>()) +
                           Cross3(m.template tail<3>(), f.template tail<3>());
  out.template tail<3>() = Cross3(m.template head<3>(), f.template tail<3>());
  return out;
}

/// r0 * Rot(axis, q): cheap for coordinate axes (the usual URDF case), Rodrigues otherwise.
template <typename T>
EIGEN_ALWAYS_INLINE Mat3<T> RotateAboutAxis(const Mat3<T>& r0, const Eigen::Vector3d& axis,
                                            const T& q) {
  using std::cos;
  using std::sin;
  const T c = cos(q);
  const T s = sin(q);
  for (int k = 0; k < 3; ++k) {
    const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
    if (axis(k1) == 0.0 && axis(k2) == 0.0) {
      // Rotation about +-e_k: columns k1, k2 rotate in their plane.
      const T sk = axis(k) > 0.0 ? s : T(-s);
      Mat3<T> out;
      out.col(k) = r0.col(k);
      out.col(k1) = c * r0.col(k1) + sk * r0.col(k2);
      out.col(k2) = c * r0.col(k2) - sk * r0.col(k1);
      return out;
    }
  }
  const Mat3<T> kx = Skew<T>(axis.cast<T>());
  const Mat3<T> aat = (axis * axis.transpose()).cast<T>();
  return r0 * (c * Mat3<T>::Identity() + s * kx + (T(1) - c) * aat);
}

/// Spatial inertia about the root origin of a body at (rotation, translation).
template <typename T>
EIGEN_ALWAYS_INLINE SpatialInertiaTpl<T> WorldInertia(const BodyInertia& body,
                                                      const Mat3<T>& rotation,
                                                      const Vec3<T>& translation) {
  SpatialInertiaTpl<T> out;
  out.mass = T(body.mass);
  const Vec3<T> c = translation + rotation * body.com.cast<T>();
  out.h = out.mass * c;
  const Mat3<T> ri = rotation * body.inertia.cast<T>();
  out.rotational.noalias() = ri * rotation.transpose();
  // Parallel axis: + m (|c|^2 1 - c c^T) = m |c|^2 1 - h c^T.
  out.rotational.noalias() -= out.h * c.transpose();
  out.rotational.diagonal().array() += out.mass * c.squaredNorm();
  return out;
}

/// Forward and backward RNEA passes; a == nullptr means zero joint accelerations.
template <typename T>
void RneaPass(const Model& model, DataTpl<T>& data, ConstRefVector<T> q, ConstRefVector<T> v,
              const Eigen::Ref<const typename DataTpl<T>::VectorX>* a) {
  const int n = model.nv();
  assert(q.size() == n && v.size() == n && (a == nullptr || a->size() == n));
  ForwardKinematics<T>(model, data, q);
  Vec6<T> v_parent = Vec6<T>::Zero();
  Vec6<T> a_parent;
  a_parent << T(0), T(0), T(0), -model.gravity.cast<T>();
  for (int i = 0; i < n; ++i) {
    const T qdd = a ? (*a)(i) : T(0);
    data.v[i] = v_parent + data.S[i] * v(i);
    data.S_dot[i] = CrossMotion<T>(data.v[i], data.S[i]);
    data.a[i] = a_parent + data.S_dot[i] * v(i) + data.S[i] * qdd;
    data.inertia[i] = WorldInertia<T>(model.bodies[i], data.rotation[i], data.translation[i]);
    data.f[i] = data.inertia[i].Apply(data.a[i]) +
                CrossForce<T>(data.v[i], data.inertia[i].Apply(data.v[i]));
    v_parent = data.v[i];
    a_parent = data.a[i];
  }
  for (int i = n - 1; i >= 0; --i) {
    if (i + 1 < n) data.f[i] += data.f[i + 1];
    const Actuator& act = model.actuators[i];
    const T qdd = a ? (*a)(i) : T(0);
    data.tau_rigid_body(i) = data.S[i].dot(data.f[i]) + T(act.reflected_inertia) * qdd;
    data.tau_friction(i) = act.FrictionTorque(v(i));
    data.tau(i) = data.tau_rigid_body(i) + data.tau_friction(i);
  }
}

/// Inverse dynamics in joint-local frames (Featherstone's RNEA), the fast path of Rnea. Body i's
/// velocity and acceleration are expressed in joint frame i, so the constant local inertias are
/// used as they are and no world kinematics is needed. Writes data.tau* only; a == nullptr means
/// zero joint accelerations.
template <typename T>
void RneaLocal(const Model& model, DataTpl<T>& data, ConstRefVector<T> q, ConstRefVector<T> v,
               const Eigen::Ref<const typename DataTpl<T>::VectorX>* a) {
  using std::cos;
  using std::sin;
  const int n = model.nv();
  assert(q.size() == n && v.size() == n && (a == nullptr || a->size() == n));
  // Motion transform parent -> i: omega' = E omega, v' = E (v - r x omega); E = Rot(q)^T R^T.
  Vec6<T> v_parent = Vec6<T>::Zero();
  Vec6<T> a_parent;
  a_parent << T(0), T(0), T(0), -model.gravity.cast<T>();
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d& x = model.joint_placement[i];
    const Eigen::Vector3d& axis = model.joint_axis[i];
    const int k = data.axis_index[i];
    const Mat3<T> e = RotateAboutAxis<T>(x.linear().cast<T>(), axis, q(i)).transpose();
    const Vec3<T> r = x.translation().cast<T>();
    auto transform = [&](const Vec6<T>& m) {
      Vec6<T> out;
      out.template head<3>().noalias() = e * m.template head<3>();
      out.template tail<3>().noalias() =
          e * (m.template tail<3>() - Cross3(r, m.template head<3>()));
      return out;
    };
    Vec6<T>& vi = data.v[i];
    Vec6<T>& ai = data.a[i];
    vi = transform(v_parent);
    ai = transform(a_parent);
    if (k >= 0) {
      // S_i = [s e_k; 0]: v_i += S q', a_i += (v_i x S) q' + S q''.
      const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
      const T sv = T(data.axis_sign[i]) * v(i);
      vi(k) += sv;
      ai(k1) += vi(k2) * sv;
      ai(k2) -= vi(k1) * sv;
      ai(3 + k1) += vi(3 + k2) * sv;
      ai(3 + k2) -= vi(3 + k1) * sv;
      if (a) ai(k) += T(data.axis_sign[i]) * (*a)(i);
    } else {
      const Vec3<T> axis_t = axis.cast<T>();
      vi.template head<3>() += axis_t * v(i);
      ai.template head<3>() += Cross3(vi.template head<3>(), axis_t) * v(i);
      ai.template tail<3>() += Cross3(vi.template tail<3>(), axis_t) * v(i);
      if (a) ai.template head<3>() += axis_t * (*a)(i);
    }
    const SpatialInertiaTpl<double>& in = data.local_inertia[i];
    SpatialInertiaTpl<T> inertia;
    inertia.mass = T(in.mass);
    inertia.h = in.h.cast<T>();
    inertia.rotational = in.rotational.cast<T>();
    data.f[i] = inertia.Apply(ai) + CrossForce<T>(vi, inertia.Apply(vi));
    data.local_rotation[i] = e;  // reused by the backward pass
    v_parent = vi;
    a_parent = ai;
  }
  for (int i = n - 1; i >= 0; --i) {
    const Actuator& act = model.actuators[i];
    const T qdd = a ? (*a)(i) : T(0);
    const Vec6<T>& fi = data.f[i];
    const T along_axis = data.axis_index[i] >= 0
                             ? T(data.axis_sign[i]) * fi(data.axis_index[i])
                             : T(fi.template head<3>().dot(model.joint_axis[i].cast<T>()));
    data.tau_rigid_body(i) = along_axis + T(act.reflected_inertia) * qdd;
    data.tau_friction(i) = act.FrictionTorque(v(i));
    data.tau(i) = data.tau_rigid_body(i) + data.tau_friction(i);
    if (i > 0) {
      // Force transform i -> parent: f = E^T f', n = E^T n' + r x f.
      const Mat3<T>& e = data.local_rotation[i];
      const Vec3<T> f = e.transpose() * fi.template tail<3>();
      const Vec3<T> nn = e.transpose() * fi.template head<3>() +
                         Cross3(model.joint_placement[i].translation().cast<T>(), f);
      data.f[i - 1].template head<3>() += nn;
      data.f[i - 1].template tail<3>() += f;
    }
  }
}

/// data.composite_inertia from data.inertia, then data.M.
template <typename T>
void MassMatrixFromInertias(const Model& model, DataTpl<T>& data) {
  const int n = model.nv();
  for (int i = n - 1; i >= 0; --i) {
    data.composite_inertia[i] = data.inertia[i];
    if (i + 1 < n) data.composite_inertia[i] += data.composite_inertia[i + 1];
  }
  for (int j = 0; j < n; ++j) {
    const Vec6<T> gamma = data.composite_inertia[j].Apply(data.S[j]);
    for (int k = 0; k <= j; ++k) {
      data.M(k, j) = data.S[k].dot(gamma);
      data.M(j, k) = data.M(k, j);
    }
    data.M(j, j) += T(model.actuators[j].reflected_inertia);
  }
}

}  // namespace internal

template <typename T>
void ForwardKinematics(const Model& model, DataTpl<T>& data, ConstRefVector<T> q) {
  using internal::Mat3;
  using internal::Vec3;
  const int n = model.nv();
  assert(q.size() == n);
  Mat3<T> r_parent = Mat3<T>::Identity();
  Vec3<T> p_parent = Vec3<T>::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d& x = model.joint_placement[i];
    const Mat3<T> r0 = r_parent * x.linear().cast<T>();
    const Vec3<T> p = p_parent + r_parent * x.translation().cast<T>();
    const Vec3<T> z = r0 * model.joint_axis[i].cast<T>();
    data.rotation[i] = internal::RotateAboutAxis<T>(r0, model.joint_axis[i], q(i));
    data.translation[i] = p;
    data.S[i].template head<3>() = z;
    data.S[i].template tail<3>() = Cross3(p, z);
    r_parent = data.rotation[i];
    p_parent = p;
  }
}

template <typename T>
Eigen::Transform<T, 3, Eigen::Isometry> ToolPose(const Model& model, const DataTpl<T>& data) {
  Eigen::Transform<T, 3, Eigen::Isometry> out;
  out.setIdentity();
  const int last = model.nv() - 1;
  out.linear() = data.rotation[last] * model.tool_placement.linear().cast<T>();
  out.translation() =
      data.translation[last] + data.rotation[last] * model.tool_placement.translation().cast<T>();
  return out;
}

template <typename T>
const VectorXT<T>& Rnea(const Model& model, DataTpl<T>& data, ConstRefVector<T> q,
                        ConstRefVector<T> v, ConstRefVector<T> a) {
  internal::RneaLocal<T>(model, data, q, v, &a);
  return data.tau;
}

template <typename T>
const typename DataTpl<T>::MatrixX& ComputeMassMatrix(const Model& model, DataTpl<T>& data,
                                                      ConstRefVector<T> q) {
  ForwardKinematics<T>(model, data, q);
  for (int i = 0; i < model.nv(); ++i) {
    data.inertia[i] =
        internal::WorldInertia<T>(model.bodies[i], data.rotation[i], data.translation[i]);
  }
  internal::MassMatrixFromInertias(model, data);
  return data.M;
}

template <typename T>
const VectorXT<T>& ForwardDynamics(const Model& model, DataTpl<T>& data, ConstRefVector<T> q,
                                   ConstRefVector<T> v, ConstRefVector<T> u) {
  internal::RneaPass<T>(model, data, q, v, nullptr);  // data.tau = bias torques
  internal::MassMatrixFromInertias(model, data);
  data.mass_llt.compute(data.M);
  data.ddq = u - data.tau;
  data.mass_llt.solveInPlace(data.ddq);
  return data.ddq;
}

template <typename T>
void ComputeRneaDerivatives(const Model& model, DataTpl<T>& data, ConstRefVector<T> q,
                            ConstRefVector<T> v, ConstRefVector<T> a) {
  using internal::CrossForce;
  using internal::CrossMotion;
  using internal::Mat6;
  using internal::Vec6;
  const int n = model.nv();
  internal::RneaPass<T>(model, data, q, v, &a);

  // Subtree sums IC_k and BC_k; B_i = -(A + A^T) + X(I_i v_i) with A = I_i (v_i x). With
  // I = [I_O, h x; -h x, m 1] and (v x) = [w x, 0; v x, w x] (v = [w; v]) the blocks of A are
  // [I_O (w x) + (h x)(v x), (h x)(w x); -(h x)(w x) + m (v x), m (w x)]: 3 x 3 products only.
  for (int i = n - 1; i >= 0; --i) {
    const SpatialInertiaTpl<T>& in = data.inertia[i];
    const internal::Mat3<T> wx = internal::Skew<T>(data.v[i].template head<3>());
    const internal::Mat3<T> vx = internal::Skew<T>(data.v[i].template tail<3>());
    const internal::Mat3<T> hx = internal::Skew<T>(in.h);
    const internal::Mat3<T> hw = hx * wx;
    internal::Mat3<T> a_tl;
    a_tl.noalias() = in.rotational * wx + hx * vx;
    const internal::Mat3<T> a_bl = in.mass * vx - hw;  // A's top right block is hw
    // X(I v) = [-(h_O x), -(h_f x); -(h_f x), 0] for the momentum I v = [h_O; h_f]; A + A^T has
    // no bottom-right block (m (w x) is skew).
    const Vec6<T> momentum = in.Apply(data.v[i]);
    const internal::Mat3<T> hf = internal::Skew<T>(momentum.template tail<3>());
    Mat6<T>& bc = data.composite_b[i];
    bc.template topLeftCorner<3, 3>() =
        -internal::Skew<T>(momentum.template head<3>()) - a_tl - a_tl.transpose();
    bc.template topRightCorner<3, 3>() = -hf - hw - a_bl.transpose();
    bc.template bottomLeftCorner<3, 3>() = -hf - a_bl - hw.transpose();
    bc.template bottomRightCorner<3, 3>().setZero();
    data.composite_inertia[i] = in;
    if (i + 1 < n) {
      bc += data.composite_b[i + 1];
      data.composite_inertia[i] += data.composite_inertia[i + 1];
    }
    // The products with S_i that every column j <= i of the derivatives reads.
    data.composite_gamma[i] = data.composite_inertia[i].Apply(data.S[i]);
    data.composite_beta[i].noalias() = bc.transpose() * data.S[i];
  }

  Vec6<T> v_parent = Vec6<T>::Zero();
  Vec6<T> a_parent;
  a_parent << T(0), T(0), T(0), -model.gravity.cast<T>();
  for (int j = 0; j < n; ++j) {
    const Vec6<T>& s_j = data.S[j];
    const Vec6<T>& sd_j = data.S_dot[j];
    const Vec6<T> u_j = CrossMotion<T>(v_parent, sd_j) + CrossMotion<T>(a_parent, s_j);
    for (int k = j; k < n; ++k) {
      const Vec6<T>& gamma = data.composite_gamma[k];
      const Vec6<T>& beta = data.composite_beta[k];
      data.dtau_dq(k, j) = beta.dot(sd_j) + gamma.dot(u_j);
      data.dtau_dv(k, j) = beta.dot(s_j) + T(2) * gamma.dot(sd_j);
      data.M(k, j) = gamma.dot(s_j);
    }
    if (j > 0) {
      const SpatialInertiaTpl<T>& ic = data.composite_inertia[j];
      const Mat6<T>& bc = data.composite_b[j];
      const Vec6<T> g = bc * sd_j + ic.Apply(u_j) + CrossForce<T>(s_j, data.f[j]);
      const Vec6<T> h = bc * s_j + T(2) * ic.Apply(sd_j);
      const Vec6<T>& gamma = data.composite_gamma[j];
      for (int k = 0; k < j; ++k) {
        data.dtau_dq(k, j) = data.S[k].dot(g);
        data.dtau_dv(k, j) = data.S[k].dot(h);
        data.M(k, j) = data.S[k].dot(gamma);
      }
    }
    v_parent = data.v[j];
    a_parent = data.a[j];
  }
  for (int k = 0; k < n; ++k) {
    using std::tanh;
    const Actuator& act = model.actuators[k];
    T dfric(act.viscous_friction);
    if (act.coulomb_friction != 0.0) {
      const T th = tanh(v(k) / T(act.coulomb_smoothing));
      dfric += T(act.coulomb_friction / act.coulomb_smoothing) * (T(1) - th * th);
    }
    data.dtau_dv(k, k) += dfric;
    data.M(k, k) += T(act.reflected_inertia);
  }
}

}  // namespace ecotraj::dynamics
