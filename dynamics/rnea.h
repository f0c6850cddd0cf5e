// Rigid-body algorithms on a serial chain of revolute joints (own code on Eigen).
//
//   ForwardKinematics(model, data, q)          joint frames and axes in the root frame
//   ToolPose(model, data)                      pose of the tool frame (after ForwardKinematics)
//   Rnea(model, data, q, v, a)                 inverse dynamics, tau = M(q) a + C(q, v) v + g(q)
//                                              + J_r a + f_v v + f_c tanh(v / eps)
//   ComputeMassMatrix(model, data, q)          M(q) incl. reflected rotor inertia J_r
//   ForwardDynamics(model, data, q, v, u)      a = M^-1 (u - tau(q, v, 0))
//   PotentialEnergy(model, data, q)            V(q) = -sum_i m_i gravity . c_i(q), whose gradient
//                                              is the gravity torque g(q) (double only)
//
// The algorithms are templates on the scalar (double, ceres::Jet); the double versions are compiled
// into the library. To use another scalar, include "dynamics/rnea_impl.h". Vectors are of size
// model.nv(); results live in `data` (see data.h) and are also returned by reference. No heap
// allocation happens in any call. Sizes are checked with assertions only: validate user input at
// the entry points (see robot_loader.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ecotraj/dynamics/data.h"
#include "ecotraj/dynamics/model.h"

namespace ecotraj::dynamics {

template <typename T>
using VectorXT = Eigen::Matrix<T, Eigen::Dynamic, 1>;
/// Vector argument; T is deduced from the Data argument only, so any Eigen vector expression of
/// the right scalar binds without a copy.
template <typename T>
using ConstRefVector = const Eigen::Ref<const typename DataTpl<T>::VectorX>&;

template <typename T>
void ForwardKinematics(const Model& model, DataTpl<T>& data, ConstRefVector<T> q);

/// Tool frame in the root frame; valid after ForwardKinematics.
template <typename T>
Eigen::Transform<T, 3, Eigen::Isometry> ToolPose(const Model& model, const DataTpl<T>& data);

/// Fills data.tau_rigid_body, data.tau_friction, data.tau and returns data.tau.
template <typename T>
const VectorXT<T>& Rnea(const Model& model, DataTpl<T>& data, ConstRefVector<T> q,
                        ConstRefVector<T> v, ConstRefVector<T> a);

/// Fills data.M (symmetric, both triangles) and returns it.
template <typename T>
const typename DataTpl<T>::MatrixX& ComputeMassMatrix(const Model& model, DataTpl<T>& data,
                                                      ConstRefVector<T> q);

/// Fills data.ddq with the accelerations under joint torques u and returns it. Also leaves
/// data.M and its Cholesky factor in data.mass_llt.
template <typename T>
const VectorXT<T>& ForwardDynamics(const Model& model, DataTpl<T>& data, ConstRefVector<T> q,
                                   ConstRefVector<T> v, ConstRefVector<T> u);

/// Gravitational potential energy of the chain (J), zero when every centre of mass is at the
/// root's height; runs ForwardKinematics. dV/dq = g(q) = Rnea(q, 0, 0) without friction, so for
/// any motion int v . g(q) dt = V(q(tf)) - V(q(0)) exactly.
double PotentialEnergy(const Model& model, Data& data, ConstRefVector<double> q);

extern template void ForwardKinematics<double>(const Model&, Data&, ConstRefVector<double>);
extern template Eigen::Isometry3d ToolPose<double>(const Model&, const Data&);
extern template const Eigen::VectorXd& Rnea<double>(const Model&, Data&, ConstRefVector<double>,
                                                    ConstRefVector<double>, ConstRefVector<double>);
extern template const Eigen::MatrixXd& ComputeMassMatrix<double>(const Model&, Data&,
                                                                 ConstRefVector<double>);
extern template const Eigen::VectorXd& ForwardDynamics<double>(const Model&, Data&,
                                                               ConstRefVector<double>,
                                                               ConstRefVector<double>,
                                                               ConstRefVector<double>);

}  // namespace ecotraj::dynamics
