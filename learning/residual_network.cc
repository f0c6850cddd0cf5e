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
  Eigen::VectorXd x(2 * nv_ + 2), base(mlp_.sizes()[1]);
  TaskBase(q0, qf, tf, x, base);
  Mlp::ForwardModeWorkspace ws = mlp_.MakeForwardModeWorkspace(1);
  Eigen::MatrixXd out(nv_, 3);
  PredictAlongXi(base, &xi, 1, &ws, out.col(0), out.col(1), out.col(2));
  y = out.col(0);
  dy_dxi = out.col(1);
  ddy_dxi = out.col(2);
}

void ResidualNetwork::TaskBase(const Eigen::Ref<const Eigen::VectorXd>& q0,
                               const Eigen::Ref<const Eigen::VectorXd>& qf, double tf,
                               Eigen::Ref<Eigen::VectorXd> x,
                               Eigen::Ref<Eigen::VectorXd> base) const {
  const int d = 2 * nv_ + 2;
  x(0) = 0.0;  // xi: not part of the task
  for (int j = 1; j < d; ++j) {
    const double raw = j <= nv_ ? q0(j - 1) : j <= 2 * nv_ ? qf(j - 1 - nv_) : tf;
    x(j) = (raw - input.shift(j)) / input.scale(j);
  }
  mlp_.FirstLayerBase(parameters, x, 0, base);
}

void ResidualNetwork::PredictAlongXi(const Eigen::Ref<const Eigen::VectorXd>& base,
                                     const double* xi, int count, Mlp::ForwardModeWorkspace* ws,
                                     Eigen::Ref<Eigen::MatrixXd> y,
                                     Eigen::Ref<Eigen::MatrixXd> dy_dxi,
                                     Eigen::Ref<Eigen::MatrixXd> ddy_dxi, const float* params_f,
                                     bool derivatives) const {
  mlp_.ForwardAlongInput(parameters, base, 0, input.shift(0), 1.0 / input.scale(0), xi, count, ws,
                         params_f, derivatives);
  const Eigen::MatrixXd& o = ws->layers.back();
  const auto sigma = output.scale.array();
  for (int g = 0; g < count; ++g) {
    const auto so = sigma * o.col(g).array();
    if (kind_ == TargetKind::kNaive) {
      y.col(g) = output.shift + so.matrix();
    } else {
      y.col(g) = (ocp::BoundaryScaling(xi[g]).value * so).matrix();
    }
    if (!derivatives) continue;
    const auto sdo = sigma * o.col(count + g).array();
    const auto sddo = sigma * o.col(2 * count + g).array();
    if (kind_ == TargetKind::kNaive) {
      dy_dxi.col(g) = sdo.matrix();
      ddy_dxi.col(g) = sddo.matrix();
    } else {
      const ocp::Derivatives2 s = ocp::BoundaryScaling(xi[g]);
      dy_dxi.col(g) = (s.d1 * so + s.value * sdo).matrix();
      ddy_dxi.col(g) = (s.d2 * so + 2.0 * s.d1 * sdo + s.value * sddo).matrix();
    }
  }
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
