#include "ecotraj/learning/gp_regressor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

#include "ecotraj/dynamics/base/error.h"
#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/learning/model_file.h"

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

namespace {

// `count` rows of x appended to z greedily by the largest Nystrom gap
// g(x) = k(x, x) - k_xz Kzz^-1 k_zx under the kernel of h (pivoted Cholesky of Knn, O(N M count)).
Eigen::MatrixXd AddInducing(const Normalizer& input, const GpHyperparameters& h,
                            const Eigen::MatrixXd& x, const Eigen::MatrixXd& z, int count) {
  const BoundaryKernel kernel(input, h);
  Eigen::MatrixXd kzz = kernel.Matrix(z, z);
  kzz.diagonal().array() += 1e-8 * std::max(kzz.diagonal().maxCoeff(), 1e-300);
  const Eigen::LLT<Eigen::MatrixXd> l(kzz);
  Eigen::MatrixXd a = kernel.Matrix(z, x);  // then L^-1 Kzx
  l.matrixL().solveInPlace(a);
  const int n = static_cast<int>(x.rows());
  Eigen::VectorXd gap(n);
  for (int i = 0; i < n; ++i) gap(i) = kernel(x.row(i), x.row(i)) - a.col(i).squaredNorm();
  Eigen::MatrixXd c(n, 0);  // the pivoted Cholesky's new columns
  Eigen::MatrixXd out = z;
  for (int k = 0; k < count && k < n; ++k) {
    int j;
    if (gap.maxCoeff(&j) <= 0.0) break;
    Eigen::VectorXd col = kernel.Matrix(x, x.row(j));
    col.noalias() -= a.transpose() * a.col(j);
    if (k > 0) col.noalias() -= c * c.row(j).transpose();
    col /= std::sqrt(gap(j));
    c.conservativeResize(Eigen::NoChange, k + 1);
    c.col(k) = col;
    gap -= col.cwiseAbs2();
    gap(j) = 0.0;
    out.conservativeResize(out.rows() + 1, Eigen::NoChange);
    out.row(out.rows() - 1) = x.row(j);
  }
  return out;
}

}  // namespace

bool GpTrainOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (inducing < 1) return fail("inducing must be >= 1");
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (hyperparameter_rows < 0) return fail("hyperparameter_rows must be >= 0");
  if (added_inducing < 0) return fail("added_inducing must be >= 0");
  if (initial_noise_variances.empty()) return fail("initial_noise_variances is empty");
  for (double v : initial_noise_variances) {
    if (!(std::isfinite(v) && v > 0.0)) {
      return fail("initial noise variance " + FormatExact(v) + " must be finite and > 0");
    }
  }
  return true;
}

GpTrainReport TrainGp(GpRegressor* gp, TargetKind kind, const ResidualDataset& train,
                      const ResidualDataset& test, const GpTrainOptions& options) {
  if (train.size() == 0) throw InvalidArgument("TrainGp: empty training set");
  if (std::string why; !options.IsValid(&why)) throw InvalidArgument("TrainGp: " + why);
  const auto start = std::chrono::steady_clock::now();
  const int n = train.nv;
  const int d = static_cast<int>(train.inputs.cols());
  const Eigen::MatrixXd& target = kind == TargetKind::kResidual ? train.residual : train.q;
  if (options.warm_start) {
    if (gp->nv() != n || gp->kind != kind || gp->input.shift.size() != d ||
        gp->output.shift.size() != n) {
      throw InvalidArgument("TrainGp: a warm start needs a regressor of this kind with " +
                            std::to_string(n) + " trained joints");
    }
  } else {
    gp->kind = kind;
    gp->input = Normalizer::Fit(train.inputs, false);
    gp->output = Normalizer::Fit(target, kind == TargetKind::kResidual);
  }
  gp->robot = train.robot;
  gp->robot_files = train.robot_files;
  gp->data_hash = train.hash;
  Eigen::MatrixXd z;
  if (!options.warm_start) {
    // Inducing inputs: a seeded random subset of the training rows.
    std::vector<int> rows(train.size());
    std::iota(rows.begin(), rows.end(), 0);
    std::mt19937 rng(options.seed);
    std::shuffle(rows.begin(), rows.end(), rng);
    rows.resize(std::min<int>(options.inducing, train.size()));
    std::sort(rows.begin(), rows.end());
    z = train.inputs(rows, Eigen::all);
  }
  GpFitOptions fit;
  fit.max_iterations = options.max_iterations;
  fit.hyperparameter_rows = options.hyperparameter_rows;
  fit.seed = options.seed + 1;  // a stream apart from the inducing draw
  GpTrainReport report;
  std::vector<Svgp> previous = std::move(gp->joints);
  gp->joints.assign(n, Svgp());
  for (int i = 0; i < n; ++i) {
    if (options.progress && i > 0) options.progress(i, n);
    const Eigen::VectorXd y = (target.col(i).array() - gp->output.shift(i)) / gp->output.scale(i);
    if (options.warm_start) {
      GpHyperparameters h = previous[i].hyperparameters();
      z = options.added_inducing > 0 ? AddInducing(gp->input, h, train.inputs,
                                                   previous[i].inducing(), options.added_inducing)
                                     : previous[i].inducing();
      report.joints.push_back(
          FitGpHyperparameters(gp->input, train.inputs, y, z, fit, &h, &gp->joints[i]));
      continue;
    }
    // Normalised targets: unit variance overall; the boundary kernel's prior variance is
    // sf^2 s(xi)^2 <= sf^2 / 256, so sf^2 starts at 256. One fit per initial noise variance,
    // the highest bound on all rows kept.
    GpFitReport best;
    double time_s = 0.0;
    for (size_t start_index = 0; start_index < options.initial_noise_variances.size();
         ++start_index) {
      GpHyperparameters h;
      h.log_lengthscales = Eigen::VectorXd::Zero(d);
      h.log_signal_variance = kind == TargetKind::kResidual ? std::log(256.0) : 0.0;
      h.log_noise_variance = std::log(options.initial_noise_variances[start_index]);
      h.boundary_scaling = kind == TargetKind::kResidual;
      Svgp candidate;
      const GpFitReport r =
          FitGpHyperparameters(gp->input, train.inputs, y, z, fit, &h, &candidate);
      time_s += r.time_s;
      if (start_index == 0 || r.final_bound > best.final_bound) {
        best = r;
        gp->joints[i] = candidate;
      }
    }
    best.time_s = time_s;
    report.joints.push_back(best);
  }
  if (options.progress) options.progress(n, n);
  auto rmse = [&](const ResidualDataset& data) {
    if (data.size() == 0) return 0.0;
    const Eigen::MatrixXd& t = kind == TargetKind::kResidual ? data.residual : data.q;
    double se = 0.0;
    for (int i = 0; i < n; ++i) {
      const Eigen::VectorXd mean =
          (gp->output.scale(i) * gp->joints[i].Means(data.inputs)).array() + gp->output.shift(i);
      se += (mean - t.col(i)).squaredNorm();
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
using model_file::FromNormalizer;
using model_file::FromVector;
using model_file::ToMatrix;
using model_file::ToNormalizer;
using model_file::ToNv;
using model_file::ToTargetKind;
using model_file::ToVector;

}  // namespace

void SaveGp(const GpRegressor& gp, const std::string& path) {
  Json m;
  m["kind"] = "svgp";
  m["target"] = TargetKindName(gp.kind);
  m["robot"] = gp.robot;
  if (gp.robot_files.known()) m["robot_files"] = model_file::FromRobotFiles(gp.robot_files);
  m["nv"] = gp.nv();
  m["data_hash"] = gp.data_hash;
  m["input_normalizer"] = FromNormalizer(gp.input);
  m["output_normalizer"] = FromNormalizer(gp.output);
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
  return model_file::NamingFile(model_file::Where(path), [&] {
    GpRegressor gp;
    gp.kind = ToTargetKind(m.at("target"));
    gp.robot = m.at("robot");
    gp.robot_files = model_file::ToRobotFiles(m);
    gp.data_hash = m.at("data_hash");
    const int nv = ToNv(m.at("nv"));
    const int d = 2 * nv + 2;
    gp.input = ToNormalizer(m.at("input_normalizer"), d, "input");
    gp.output = ToNormalizer(m.at("output_normalizer"), nv, "output");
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
      const Json& inducing = j.at("inducing");
      if (!inducing.is_array() || inducing.empty()) throw ModelFileError("no inducing point");
      if (inducing.size() > static_cast<size_t>(kMaxInducing)) {
        throw ModelFileError("joint " + std::to_string(i + 1) + " has " +
                             std::to_string(inducing.size()) + " inducing points, at most " +
                             std::to_string(kMaxInducing) + " are accepted");
      }
      const int mi = static_cast<int>(inducing.size());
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
  });
}

}  // namespace ecotraj::learning
