#include "ecotraj/learning/mlp.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <random>

#include "ecotraj/learning/matmul.h"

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
  ForwardModeWorkspace ws = MakeForwardModeWorkspace(1);
  // First layer at the one point: z = W_1 x + b_1, dz = W_1[:, input], ddz = 0.
  const Eigen::Map<const Eigen::MatrixXd> w(params.data() + weight_offset_[0], sizes_[1],
                                            sizes_[0]);
  const Eigen::Map<const Eigen::VectorXd> b(params.data() + bias_offset_[0], sizes_[1]);
  Eigen::MatrixXd& first = ws.layers[0];
  first.col(0).noalias() = w * x;
  first.col(0) += b;
  first.col(1) = w.col(input);
  first.col(2).setZero();
  ForwardModeLayers(params, 1, &ws);
  const Eigen::MatrixXd& out = ws.layers.back();
  y = out.col(0);
  dy = out.col(1);
  ddy = out.col(2);
}

Mlp::ForwardModeWorkspace Mlp::MakeForwardModeWorkspace(int capacity, bool float32) const {
  ForwardModeWorkspace ws;
  ws.capacity = capacity;
  for (size_t l = 1; l < sizes_.size(); ++l) {
    ws.layers.push_back(Eigen::MatrixXd::Zero(sizes_[l], 3 * capacity));
    if (float32) ws.layers_f.push_back(Eigen::MatrixXf::Zero(sizes_[l], 3 * capacity));
  }
  return ws;
}

void Mlp::FirstLayerBase(const Eigen::Ref<const Eigen::VectorXd>& params,
                         const Eigen::Ref<const Eigen::VectorXd>& x, int input,
                         Eigen::Ref<Eigen::VectorXd> base) const {
  const int h1 = sizes_[1], d = sizes_[0];
  const Eigen::Map<const Eigen::MatrixXd> w1(params.data() + weight_offset_[0], h1, d);
  base = Eigen::Map<const Eigen::VectorXd>(params.data() + bias_offset_[0], h1);
  for (int j = 0; j < d; ++j) {
    if (j != input) base += w1.col(j) * x(j);
  }
}

void Mlp::ForwardAlongInput(const Eigen::Ref<const Eigen::VectorXd>& params,
                            const Eigen::Ref<const Eigen::VectorXd>& base, int input, double shift,
                            double gain, const double* t, int count, ForwardModeWorkspace* ws,
                            const float* params_f, bool derivatives) const {
  assert(count <= ws->capacity);
  // First layer: z = base + w_in x(t), dz/dt = w_in gain (constant), d2z/dt2 = 0.
  const Eigen::Map<const Eigen::MatrixXd> w1(params.data() + weight_offset_[0], sizes_[1],
                                             sizes_[0]);
  if (params_f != nullptr) {
    assert(ws->layers_f.size() == ws->layers.size());
    Eigen::MatrixXf& a = ws->layers_f[0];
    for (int g = 0; g < count; ++g) {
      a.col(g) = (base + w1.col(input) * ((t[g] - shift) * gain)).cast<float>();
    }
    for (int g = 0; g < count; ++g) {
      a.col(count + g) = (w1.col(input) * gain).cast<float>();
      a.col(2 * count + g).setZero();
    }
    ForwardModeLayersFloat(params, params_f, count, ws);
    return;
  }
  Eigen::MatrixXd& a = ws->layers[0];
  for (int g = 0; g < count; ++g) a.col(g) = base + w1.col(input) * ((t[g] - shift) * gain);
  if (derivatives) {
    for (int g = 0; g < count; ++g) {
      a.col(count + g) = w1.col(input) * gain;
      a.col(2 * count + g).setZero();
    }
  }
  ForwardModeLayers(params, count, ws, derivatives);
}

void Mlp::ForwardModeLayersFloat(const Eigen::Ref<const Eigen::VectorXd>& params,
                                 const float* params_f, int count, ForwardModeWorkspace* ws) const {
  const int layers = static_cast<int>(sizes_.size()) - 1;
  std::vector<Eigen::MatrixXf>& act = ws->layers_f;
  for (int l = 1; l <= layers; ++l) {
    const int rows = sizes_[l], cols = sizes_[l - 1];
    Eigen::MatrixXf& out = act[l - 1];
    if (l >= 2) {
      MatMul(params_f + weight_offset_[l - 1], rows, act[l - 2].data(), cols, out.data(), rows,
             rows, cols, 3 * count);
    }
    if (l == layers) break;
    if (l >= 2) {
      const Eigen::Map<const Eigen::VectorXf> b(params_f + bias_offset_[l - 1], rows);
      out.leftCols(count).colwise() += b;
    }
    const long size = static_cast<long>(rows) * count;
    TanhLayer(out.data(), out.data() + size, out.data() + 2 * size, size);
  }
  // The output layer in double, its bias added in double (the first layer's is in `base`).
  Eigen::MatrixXd& y = ws->layers.back();
  y.leftCols(3 * count) = act.back().leftCols(3 * count).cast<double>();
  if (layers >= 2) {
    const Eigen::Map<const Eigen::VectorXd> b(params.data() + bias_offset_[layers - 1],
                                              sizes_[layers]);
    y.leftCols(count).colwise() += b;
  }
}

void Mlp::ForwardModeLayers(const Eigen::Ref<const Eigen::VectorXd>& params, int count,
                            ForwardModeWorkspace* ws, bool derivatives) const {
  // Each layer's activations are [h, dh/dt, d2h/dt2] side by side (3 count columns), so the
  // pre-activations of the next layer are one matrix product; its bias enters the values only.
  // Without derivatives, the value blocks alone (the same products on their columns).
  const int layers = static_cast<int>(sizes_.size()) - 1;
  const int columns = derivatives ? 3 * count : count;
  std::vector<Eigen::MatrixXd>& act = ws->layers;
  const auto activate = [&](double* a, long size) {
    if (derivatives) {
      TanhLayer(a, a + size, a + 2 * size, size);
    } else {
      Tanh(a, size);
    }
  };
  if (layers > 1) activate(act[0].data(), static_cast<long>(sizes_[1]) * count);
  for (int l = 2; l <= layers; ++l) {
    const int rows = sizes_[l], cols = sizes_[l - 1];
    const Eigen::Map<const Eigen::VectorXd> b(params.data() + bias_offset_[l - 1], rows);
    Eigen::MatrixXd& out = act[l - 1];
    MatMul(params.data() + weight_offset_[l - 1], rows, act[l - 2].data(), cols, out.data(), rows,
           rows, cols, columns);
    out.leftCols(count).colwise() += b;
    if (l == layers) break;
    activate(out.data(), static_cast<long>(rows) * count);
  }
}

void Mlp::ForwardAlongInputTaped(const Eigen::Ref<const Eigen::VectorXd>& params,
                                 const Eigen::Ref<const Eigen::MatrixXd>& x, int input, double gain,
                                 AlongInputTape* tape) const {
  const int layers = static_cast<int>(sizes_.size()) - 1;
  const int count = static_cast<int>(x.cols());
  assert(x.rows() == sizes_[0] && input >= 0 && input < sizes_[0]);
  tape->a.resize(layers + 1);
  tape->dz.resize(layers);
  Eigen::MatrixXd& a0 = tape->a[0];
  a0.resize(sizes_[0], 3 * count);
  a0.leftCols(count) = x;
  a0.rightCols(2 * count).setZero();
  a0.row(input).segment(count, count).setConstant(gain);
  for (int l = 1; l <= layers; ++l) {
    const Eigen::Map<const Eigen::MatrixXd> w(params.data() + weight_offset_[l - 1], sizes_[l],
                                              sizes_[l - 1]);
    const Eigen::Map<const Eigen::VectorXd> b(params.data() + bias_offset_[l - 1], sizes_[l]);
    Eigen::MatrixXd& out = tape->a[l];
    out.resize(sizes_[l], 3 * count);
    out.noalias() = w * tape->a[l - 1];  // [z | z' | z''] (the bias enters z alone)
    out.leftCols(count).colwise() += b;
    if (l == layers) break;
    // h = tanh z, h' = t' z', h'' = t'' z'^2 + t' z'', with t' = 1 - h^2, t'' = -2 h t'.
    Eigen::MatrixXd& dz = tape->dz[l];
    dz = out.rightCols(2 * count);
    auto h = out.leftCols(count).array();
    h = 1.0 - 2.0 / (1.0 + (2.0 * h).exp());
    const auto z1 = dz.leftCols(count).array();
    const auto z2 = dz.rightCols(count).array();
    out.middleCols(count, count).array() = (1.0 - h.square()) * z1;
    out.rightCols(count).array() = (1.0 - h.square()) * (z2 - 2.0 * h * z1.square());
  }
}

void Mlp::BackwardAlongInput(const Eigen::Ref<const Eigen::VectorXd>& params,
                             const Eigen::Ref<const Eigen::MatrixXd>& dl, AlongInputTape* tape,
                             Eigen::Ref<Eigen::VectorXd> gradient) const {
  const int layers = static_cast<int>(sizes_.size()) - 1;
  const int count = static_cast<int>(tape->a[0].cols()) / 3;
  assert(dl.rows() == sizes_[layers] && dl.cols() == 3 * count);
  tape->seed.resize(layers + 1);
  tape->seed[layers] = dl;  // dL/d[z | z' | z''] of the linear output layer
  for (int l = layers; l >= 1; --l) {
    const Eigen::MatrixXd& seed = tape->seed[l];
    Eigen::Map<Eigen::MatrixXd> gw(gradient.data() + weight_offset_[l - 1], sizes_[l],
                                   sizes_[l - 1]);
    Eigen::Map<Eigen::VectorXd> gb(gradient.data() + bias_offset_[l - 1], sizes_[l]);
    // z = W a + b, z' = W a', z'' = W a'': dW += [gz | gz' | gz''] [a | a' | a'']^T.
    gw.noalias() += seed * tape->a[l - 1].transpose();
    gb += seed.leftCols(count).rowwise().sum();
    if (l == 1) break;
    const Eigen::Map<const Eigen::MatrixXd> w(params.data() + weight_offset_[l - 1], sizes_[l],
                                              sizes_[l - 1]);
    Eigen::MatrixXd& prev = tape->seed[l - 1];
    prev.resize(sizes_[l - 1], 3 * count);
    prev.noalias() = w.transpose() * seed;  // dL/d[h | h' | h''] of layer l - 1
    // Through h = tanh z, h' = t1 z', h'' = t2 z'^2 + t1 z'' (t1, t2, t3 the first three
    // derivatives of tanh: t1 = 1 - h^2, t2 = -2 h t1, t3 = t1 (6 h^2 - 2)):
    //   gz'' = gh'' t1,  gz' = gh' t1 + 2 gh'' t2 z',
    //   gz = gh t1 + gh' t2 z' + gh'' (t3 z'^2 + t2 z'').
    const auto h = tape->a[l - 1].leftCols(count).array();
    const Eigen::MatrixXd& dz = tape->dz[l - 1];
    const auto z1 = dz.leftCols(count).array();
    const auto z2 = dz.rightCols(count).array();
    for (int c = 0; c < count; ++c) {
      for (int i = 0; i < sizes_[l - 1]; ++i) {
        const double hi = h(i, c), t1 = 1.0 - hi * hi, t2 = -2.0 * hi * t1,
                     t3 = t1 * (6.0 * hi * hi - 2.0), d1 = z1(i, c), d2 = z2(i, c);
        double& g0 = prev(i, c);
        double& g1 = prev(i, count + c);
        double& g2 = prev(i, 2 * count + c);
        g0 = g0 * t1 + g1 * t2 * d1 + g2 * (t3 * d1 * d1 + t2 * d2);
        g1 = g1 * t1 + 2.0 * g2 * t2 * d1;
        g2 = g2 * t1;
      }
    }
  }
}

}  // namespace ecotraj::learning
