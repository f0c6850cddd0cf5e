// Analytic derivatives of inverse dynamics: d tau / d q, d tau / d v and d tau / d a = M(q).
//
// Method (root-frame spatial algebra, O(n^2) with n 6x6 products). With S_j the root-frame axis of
// joint j, S_dot_j = v_j x S_j, and for body i the matrix
//     B_i = (v_i x*) I_i - I_i (v_i x) + X(I_i v_i),    X(h) m := m x* h,
// and the subtree sums IC_k = sum_{i>=k} I_i, BC_k = sum_{i>=k} B_i, F_k = sum_{i>=k} f_i,
// U_j = v_{j-1} x S_dot_j + a_{j-1} x S_j (v_{-1} = 0, a_{-1} = -g), the torque derivatives are
//     j <= k:  d tau_k / d q_j = S_k^T (BC_k S_dot_j + IC_k U_j)
//              d tau_k / d v_j = S_k^T (BC_k S_j + 2 IC_k S_dot_j)
//     j >  k:  d tau_k / d q_j = S_k^T (BC_j S_dot_j + IC_j U_j + S_j x* F_j)
//              d tau_k / d v_j = S_k^T (BC_j S_j + 2 IC_j S_dot_j)
// plus the friction derivative on the diagonal of d tau / d v. They follow from d S_k / d q_j =
// S_j x S_k (j <= k) by the chain rule through the RNEA recursion; the tests check them against
// central finite differences and against ceres::Jet.
#pragma once

#include "ecotraj/dynamics/rnea.h"

namespace ecotraj::dynamics {

/// Fills data.tau* (as Rnea), data.dtau_dq, data.dtau_dv and data.M.
template <typename T>
void ComputeRneaDerivatives(const Model& model, DataTpl<T>& data, ConstRefVector<T> q,
                            ConstRefVector<T> v, ConstRefVector<T> a);

extern template void ComputeRneaDerivatives<double>(const Model&, Data&, ConstRefVector<double>,
                                                    ConstRefVector<double>, ConstRefVector<double>);

}  // namespace ecotraj::dynamics
