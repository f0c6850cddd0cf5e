#include "dynamics/rnea_impl.h"

namespace ecotraj::dynamics {

template void ForwardKinematics<double>(const Model&, Data&, ConstRefVector<double>);
template Eigen::Isometry3d ToolPose<double>(const Model&, const Data&);
template const Eigen::VectorXd& Rnea<double>(const Model&, Data&, ConstRefVector<double>,
                                             ConstRefVector<double>, ConstRefVector<double>);
template const Eigen::MatrixXd& ComputeMassMatrix<double>(const Model&, Data&,
                                                          ConstRefVector<double>);
template const Eigen::VectorXd& ForwardDynamics<double>(const Model&, Data&, ConstRefVector<double>,
                                                        ConstRefVector<double>,
                                                        ConstRefVector<double>);

}  // namespace ecotraj::dynamics
