#include "learning/gp_regressor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

namespace ecotraj::learning {

void GpRegressor::Predict(double xi, const Eigen::VectorXd& q0, const Eigen::VectorXd& qf,
                          double tf, Eigen::VectorXd* mean, Eigen::VectorXd* std_dev) const {
  const int n = nv();
  Eigen::RowVectorXd x(2 * n + 2);
  x(0) = xi;
  x.segment(1, n) = q0.transpose();
  x.segment(1 + n, n) = qf.transpose();
  x(2 * n + 1) = tf;
  mean->resize(n);
  std_dev->resize(n);
  for (int i = 0; i < n; ++i) {
    (*mean)(i) = output.shift(i) + output.scale(i) * joints[i].mean(x);
    (*std_dev)(i) = output.scale(i) * std::sqrt(joints[i].variance(x));
  }
}

GpTrainReport TrainGp(GpRegressor* gp, TargetKind kind, const ResidualDataset& train,
                      const ResidualDataset& test, const GpTrainOptions& options) {
  if (train.size() == 0) throw std::invalid_argument("TrainGp: empty training set");
  if (options.inducing < 1 || options.max_iterations < 0) {
    throw std::invalid_argument("TrainGp: inducing >= 1 and max_iterations >= 0 required");
  }
  const auto start = std::chrono::steady_clock::now();
  const int n = train.nv;
  gp->kind = kind;
  gp->robot = train.robot;
  gp->data_hash = train.hash;
  gp->input = Normalizer::Fit(train.inputs, false);
  const Eigen::MatrixXd& target = kind == TargetKind::kResidual ? train.residual : train.q;
  gp->output = Normalizer::Fit(target, kind == TargetKind::kResidual);
  // Inducing inputs: a seeded random subset of the training rows.
  std::vector<int> rows(train.size());
  std::iota(rows.begin(), rows.end(), 0);
  std::mt19937 rng(options.seed);
  std::shuffle(rows.begin(), rows.end(), rng);
  rows.resize(std::min<int>(options.inducing, train.size()));
  std::sort(rows.begin(), rows.end());
  Eigen::MatrixXd z(rows.size(), train.inputs.cols());
  for (size_t k = 0; k < rows.size(); ++k) z.row(k) = train.inputs.row(rows[k]);
  GpTrainReport report;
  gp->joints.assign(n, Svgp());
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd y = (target.col(i).array() - gp->output.shift(i)) / gp->output.scale(i);
    GpHyperparameters h;
    h.log_lengthscales = Eigen::VectorXd::Zero(train.inputs.cols());
    // Normalised targets: unit variance overall; the boundary kernel's prior variance is
    // sf^2 s(xi)^2 <= sf^2 / 256, so start with sf^2 = 256.
    h.log_signal_variance = kind == TargetKind::kResidual ? std::log(256.0) : 0.0;
    h.log_noise_variance = std::log(1e-4);
    h.boundary_scaling = kind == TargetKind::kResidual;
    report.joints.push_back(FitGpHyperparameters(gp->input, train.inputs, y, z, &h, &gp->joints[i],
                                                 options.max_iterations));
  }
  auto rmse = [&](const ResidualDataset& d) {
    if (d.size() == 0) return 0.0;
    const Eigen::MatrixXd& t = kind == TargetKind::kResidual ? d.residual : d.q;
    double se = 0.0;
    Eigen::VectorXd mean, std_dev;
    for (int k = 0; k < d.size(); ++k) {
      gp->Predict(d.inputs(k, 0), d.inputs.row(k).segment(1, n).transpose(),
                  d.inputs.row(k).segment(1 + n, n).transpose(), d.inputs(k, 2 * n + 1), &mean,
                  &std_dev);
      se += (mean - t.row(k).transpose()).squaredNorm();
    }
    return std::sqrt(se / t.size());
  };
  report.train_rmse = rmse(train);
  report.test_rmse = rmse(test);
  report.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ecotraj::learning
