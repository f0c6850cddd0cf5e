#include "ecotraj/dynamics/rnea_impl.h"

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

double PotentialEnergy(const Model& model, Data& data, ConstRefVector<double> q) {
  ForwardKinematics<double>(model, data, q);
  double v = 0.0;
  for (int i = 0; i < model.nv(); ++i) {
    const BodyInertia& b = model.bodies[i];
    const Eigen::Vector3d c = data.translation[i] + data.rotation[i] * b.com;
    v -= b.mass * model.gravity.dot(c);
  }
  return v;
}

}  // namespace ecotraj::dynamics
