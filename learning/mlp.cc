#include "ecotraj/learning/mlp.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <random>

namespace ecotraj::learning {

Mlp::Mlp(std::vector<int> sizes) : sizes_(std::move(sizes)) {
  assert(sizes_.size() >= 2);
  for (size_t l = 1; l < sizes_.size(); ++l) {
    weight_offset_.push_back(num_parameters_);
    for (int k = 0; k < sizes_[l] * sizes_[l - 1]; ++k)
      weight_indices_.push_back(num_parameters_ + k);
    num_parameters_ += sizes_[l] * sizes_[l - 1];
    bias_offset_.push_back(num_parameters_);
    num_parameters_ += sizes_[l];
  }
}

Eigen::VectorXd Mlp::InitialParameters(unsigned seed) const {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(num_parameters_);
  std::mt19937 rng(seed);
  for (size_t l = 1; l < sizes_.size(); ++l) {
    const double bound = std::sqrt(6.0 / (sizes_[l] + sizes_[l - 1]));
    std::uniform_real_distribution<double> dist(-bound, bound);
    for (int k = 0; k < sizes_[l] * sizes_[l - 1]; ++k) p(weight_offset_[l - 1] + k) = dist(rng);
  }
  return p;
}

int Mlp::BlockColumns() const {
  int width = 0;
  for (int s : sizes_) width += s;
  const int columns = (512 * 1024) / (2 * 8 * width);
  return std::max(32, columns / 8 * 8);
}

void Mlp::Forward(const Eigen::Ref<const Eigen::VectorXd>& params,
                  const Eigen::Ref<const Eigen::MatrixXd>& x, Workspace* ws,
                  Eigen::MatrixXd* y) const {
  const int layers = static_cast<int>(sizes_.size()) - 1;
  ws->h.resize(layers + 1);
  ws->h[0] = x;
  for (int l = 1; l <= layers; ++l) {
    const Eigen::Map<const Eigen::MatrixXd> w(params.data() + weight_offset_[l - 1], sizes_[l],
                                              sizes_[l - 1]);
    const Eigen::Map<const Eigen::VectorXd> b(params.data() + bias_offset_[l - 1], sizes_[l]);
    Eigen::MatrixXd& h = ws->h[l];
    h.resize(sizes_[l], x.cols());
    h.noalias() = w * ws->h[l - 1];
    h.colwise() += b;
    // tanh through the vectorised exp: 1 - 2 / (1 + e^{2z}) (exact limits +-1 for large |z|).
    if (l < layers) h = 1.0 - 2.0 / (1.0 + (2.0 * h.array()).exp());
  }
  *y = ws->h[layers];
}

void Mlp::Backward(const Eigen::Ref<const Eigen::VectorXd>& params,
                   const Eigen::Ref<const Eigen::MatrixXd>& dl_dy, Workspace* ws,
                   Eigen::Ref<Eigen::VectorXd> gradient) const {
  const int layers = static_cast<int>(sizes_.size()) - 1;
  ws->delta.resize(layers + 1);
  ws->delta[layers] = dl_dy;  // dL/dz of the linear output layer
  for (int l = layers; l >= 1; --l) {
    const Eigen::MatrixXd& delta = ws->delta[l];
    Eigen::Map<Eigen::MatrixXd> gw(gradient.data() + weight_offset_[l - 1], sizes_[l],
                                   sizes_[l - 1]);
    Eigen::Map<Eigen::VectorXd> gb(gradient.data() + bias_offset_[l - 1], sizes_[l]);
    gw.noalias() += delta * ws->h[l - 1].transpose();
    gb += delta.rowwise().sum();
    if (l > 1) {
      const Eigen::Map<const Eigen::MatrixXd> w(params.data() + weight_offset_[l - 1], sizes_[l],
                                                sizes_[l - 1]);
      Eigen::MatrixXd& prev = ws->delta[l - 1];
      prev.resize(sizes_[l - 1], delta.cols());
      prev.noalias() = w.transpose() * delta;
      // tanh'(z) = 1 - h^2.
      prev.array() *= 1.0 - ws->h[l - 1].array().square();
    }
  }
}

void Mlp::ForwardWithInputDerivatives(const Eigen::Ref<const Eigen::VectorXd>& params,
                                      const Eigen::Ref<const Eigen::VectorXd>& x, int input,
                                      Eigen::Ref<Eigen::VectorXd> y, Eigen::Ref<Eigen::VectorXd> dy,
                                      Eigen::Ref<Eigen::VectorXd> ddy) const {
  const int layers = static_cast<int>(sizes_.size()) - 1;
  Eigen::VectorXd h = x, dh = Eigen::VectorXd::Zero(x.size()), ddh = dh;
  dh(input) = 1.0;
  for (int l = 1; l <= layers; ++l) {
    const Eigen::Map<const Eigen::MatrixXd> w(params.data() + weight_offset_[l - 1], sizes_[l],
                                              sizes_[l - 1]);
    const Eigen::Map<const Eigen::VectorXd> b(params.data() + bias_offset_[l - 1], sizes_[l]);
    Eigen::VectorXd z = w * h + b, dz = w * dh, ddz = w * ddh;
    if (l < layers) {
      // h = tanh z: h' = (1 - h^2) z', h'' = (1 - h^2) z'' - 2 h (1 - h^2) z'^2.
      const Eigen::ArrayXd t = z.array().tanh();
      const Eigen::ArrayXd sech2 = 1.0 - t.square();
      h = t.matrix();
      dh = (sech2 * dz.array()).matrix();
      ddh = (sech2 * ddz.array() - 2.0 * t * sech2 * dz.array().square()).matrix();
    } else {
      h = z;
      dh = dz;
      ddh = ddz;
    }
  }
  y = h;
  dy = dh;
  ddy = ddh;
}

}  // namespace ecotraj::learning
