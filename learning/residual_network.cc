#include "ecotraj/learning/residual_network.h"

#include <cmath>

#include "ecotraj/ocp/prior.h"

namespace ecotraj::learning {

const char* TargetKindName(TargetKind kind) {
  return kind == TargetKind::kResidual ? "residual" : "naive";
}

Normalizer Normalizer::Fit(const Eigen::MatrixXd& x, bool zero_shift) {
  Normalizer n;
  const double rows = std::max<double>(1.0, x.rows());
  if (zero_shift) {
    n.shift = Eigen::VectorXd::Zero(x.cols());
  } else {
    n.shift = x.colwise().mean().transpose();
  }
  n.scale.resize(x.cols());
  for (int c = 0; c < x.cols(); ++c) {
    const double s = std::sqrt((x.col(c).array() - n.shift(c)).square().sum() / rows);
    n.scale(c) = s > 1e-12 ? s : 1.0;
  }
  return n;
}

ResidualNetwork::ResidualNetwork(TargetKind kind, int nv, const std::vector<int>& hidden)
    : kind_(kind), nv_(nv), mlp_([&] {
        std::vector<int> sizes = {2 * nv + 2};
        sizes.insert(sizes.end(), hidden.begin(), hidden.end());
        sizes.push_back(nv);
        return sizes;
      }()) {
  input.shift = Eigen::VectorXd::Zero(2 * nv + 2);
  input.scale = Eigen::VectorXd::Ones(2 * nv + 2);
  output.shift = Eigen::VectorXd::Zero(nv);
  output.scale = Eigen::VectorXd::Ones(nv);
  parameters = mlp_.InitialParameters(0);
}

void ResidualNetwork::Predict(double xi, const Eigen::VectorXd& q0, const Eigen::VectorXd& qf,
                              double tf, Eigen::Ref<Eigen::VectorXd> y,
                              Eigen::Ref<Eigen::VectorXd> dy_dxi,
                              Eigen::Ref<Eigen::VectorXd> ddy_dxi) const {
  const int d = 2 * nv_ + 2;
  Eigen::VectorXd x(d);
  x(0) = xi;
  x.segment(1, nv_) = q0;
  x.segment(1 + nv_, nv_) = qf;
  x(d - 1) = tf;
  const Eigen::VectorXd xn = (x - input.shift).cwiseQuotient(input.scale);
  Eigen::VectorXd o(nv_), doz(nv_), ddoz(nv_);
  mlp_.ForwardWithInputDerivatives(parameters, xn, 0, o, doz, ddoz);
  const double k = 1.0 / input.scale(0);  // d xi~ / d xi
  const Eigen::ArrayXd sigma = output.scale.array();
  const Eigen::ArrayXd so = sigma * o.array(), sdo = sigma * doz.array() * k,
                       sddo = sigma * ddoz.array() * (k * k);
  if (kind_ == TargetKind::kNaive) {
    y = output.shift + so.matrix();
    dy_dxi = sdo.matrix();
    ddy_dxi = sddo.matrix();
    return;
  }
  const ocp::Derivatives2 s = ocp::BoundaryScaling(xi);
  y = (s.value * so).matrix();
  dy_dxi = (s.d1 * so + s.value * sdo).matrix();
  ddy_dxi = (s.d2 * so + 2.0 * s.d1 * sdo + s.value * sddo).matrix();
}

Eigen::MatrixXd ResidualNetwork::PredictBatch(const Eigen::MatrixXd& inputs) const {
  Eigen::MatrixXd xn = (inputs.rowwise() - input.shift.transpose()).array().rowwise() /
                       input.scale.transpose().array();
  Mlp::Workspace ws;
  Eigen::MatrixXd o;
  mlp_.Forward(parameters, xn.transpose(), &ws, &o);
  Eigen::MatrixXd y = (o.array().colwise() * output.scale.array()).transpose();
  if (kind_ == TargetKind::kNaive) {
    y.rowwise() += output.shift.transpose();
  } else {
    for (int k = 0; k < y.rows(); ++k) y.row(k) *= ocp::BoundaryScaling(inputs(k, 0)).value;
  }
  return y;
}

}  // namespace ecotraj::learning
