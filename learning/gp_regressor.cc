#include "learning/gp_regressor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

#include "learning/model_file.h"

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

namespace ecotraj::learning {
namespace {

using Json = model_file::Json;
using model_file::FromMatrix;
using model_file::FromVector;
using model_file::ToMatrix;
using model_file::ToVector;

}  // namespace

void SaveGp(const GpRegressor& gp, const std::string& path) {
  Json m;
  m["kind"] = "svgp";
  m["target"] = TargetKindName(gp.kind);
  m["robot"] = gp.robot;
  m["nv"] = gp.nv();
  m["data_hash"] = gp.data_hash;
  m["input_normalizer"] = {{"shift", FromVector(gp.input.shift)},
                           {"scale", FromVector(gp.input.scale)}};
  m["output_normalizer"] = {{"shift", FromVector(gp.output.shift)},
                            {"scale", FromVector(gp.output.scale)}};
  Json joints = Json::array();
  for (const Svgp& j : gp.joints) {
    const SvgpState s = j.State();
    joints.push_back({{"log_lengthscales", FromVector(s.hyperparameters.log_lengthscales)},
                      {"log_signal_variance", s.hyperparameters.log_signal_variance},
                      {"log_noise_variance", s.hyperparameters.log_noise_variance},
                      {"boundary_scaling", s.hyperparameters.boundary_scaling},
                      {"bound", s.bound},
                      {"inducing", FromMatrix(s.inducing)},
                      {"alpha", FromVector(s.alpha)},
                      {"kmm", FromMatrix(s.kmm)},
                      {"b", FromMatrix(s.b)}});
  }
  m["joints"] = joints;
  model_file::Write(path, m, -1);
}

GpRegressor LoadGp(const std::string& path) {
  const Json m = model_file::Read(path, "svgp");
  const std::string where = "model file '" + path + "'";
  try {
    GpRegressor gp;
    const std::string target = m.at("target");
    if (target != "residual" && target != "naive") throw ModelFileError("unknown target");
    gp.kind = target == "residual" ? TargetKind::kResidual : TargetKind::kNaive;
    gp.robot = m.at("robot");
    gp.data_hash = m.at("data_hash");
    const int nv = m.at("nv");
    const int d = 2 * nv + 2;
    if (nv < 1) throw ModelFileError("nv must be >= 1");
    gp.input.shift = ToVector(m.at("input_normalizer").at("shift"), d, "input shift");
    gp.input.scale = ToVector(m.at("input_normalizer").at("scale"), d, "input scale");
    gp.output.shift = ToVector(m.at("output_normalizer").at("shift"), nv, "output shift");
    gp.output.scale = ToVector(m.at("output_normalizer").at("scale"), nv, "output scale");
    const Json& joints = m.at("joints");
    if (!joints.is_array() || static_cast<int>(joints.size()) != nv) {
      throw ModelFileError("joints must have " + std::to_string(nv) + " entries");
    }
    for (int i = 0; i < nv; ++i) {
      const Json& j = joints[i];
      SvgpState s;
      s.hyperparameters.log_lengthscales = ToVector(j.at("log_lengthscales"), d, "lengthscales");
      s.hyperparameters.log_signal_variance = j.at("log_signal_variance");
      s.hyperparameters.log_noise_variance = j.at("log_noise_variance");
      s.hyperparameters.boundary_scaling = j.at("boundary_scaling");
      s.bound = j.at("bound");
      const int mi = static_cast<int>(j.at("inducing").size());
      if (mi < 1) throw ModelFileError("no inducing point");
      s.inducing = ToMatrix(j.at("inducing"), mi, d, "inducing");
      s.alpha = ToVector(j.at("alpha"), mi, "alpha");
      s.kmm = ToMatrix(j.at("kmm"), mi, mi, "kmm");
      s.b = ToMatrix(j.at("b"), mi, mi, "b");
      Svgp svgp;
      if (!svgp.SetState(gp.input, s))
        throw ModelFileError("joint matrices are not positive definite");
      gp.joints.push_back(svgp);
    }
    return gp;
  } catch (const ModelFileError& e) {
    throw ModelFileError(where + ": " + e.what());
  } catch (const std::exception& e) {
    throw ModelFileError(where + " is missing a field or has a wrong type: " + e.what());
  }
}

}  // namespace ecotraj::learning
