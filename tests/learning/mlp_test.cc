// The tanh MLP (learning/mlp.h): parameter layout and a hand-computed forward pass, the parameter
// count, the block size for blocked evaluation, seeded Glorot initialisation with zero biases,
// back-propagation against central finite differences for several architectures, the
// forward-mode input derivatives (first and second) against finite differences, and the batched
// forward mode along one input against the one-point one.
#include "ecotraj/learning/mlp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

namespace ecotraj::learning {
namespace {

Eigen::VectorXd RandomVector(int n, std::mt19937& rng, double stddev = 1.0) {
  std::normal_distribution<double> dist(0.0, stddev);
  Eigen::VectorXd v(n);
  for (int k = 0; k < n; ++k) v(k) = dist(rng);
  return v;
}

Eigen::MatrixXd RandomMatrix(int rows, int cols, std::mt19937& rng, double stddev = 1.0) {
  std::normal_distribution<double> dist(0.0, stddev);
  Eigen::MatrixXd m(rows, cols);
  for (int c = 0; c < cols; ++c) {
    for (int r = 0; r < rows; ++r) m(r, c) = dist(rng);
  }
  return m;
}

// Our own count: W_l (out x in) and b_l (out) per layer.
int ExpectedParameters(const std::vector<int>& sizes) {
  int n = 0;
  for (size_t l = 1; l < sizes.size(); ++l) n += sizes[l] * sizes[l - 1] + sizes[l];
  return n;
}

// Our own reference forward pass from the documented layout (W_l column-major, then b_l).
Eigen::MatrixXd ReferenceForward(const std::vector<int>& sizes, const Eigen::VectorXd& p,
                                 const Eigen::MatrixXd& x) {
  Eigen::MatrixXd h = x;
  int offset = 0;
  const int layers = static_cast<int>(sizes.size()) - 1;
  for (int l = 1; l <= layers; ++l) {
    Eigen::MatrixXd w(sizes[l], sizes[l - 1]);
    for (int c = 0; c < sizes[l - 1]; ++c) {
      for (int r = 0; r < sizes[l]; ++r) w(r, c) = p(offset++);
    }
    Eigen::VectorXd b(sizes[l]);
    for (int r = 0; r < sizes[l]; ++r) b(r) = p(offset++);
    Eigen::MatrixXd z(sizes[l], h.cols());
    for (int k = 0; k < h.cols(); ++k) {
      for (int r = 0; r < sizes[l]; ++r) {
        double s = b(r);
        for (int c = 0; c < sizes[l - 1]; ++c) s += w(r, c) * h(c, k);
        z(r, k) = l < layers ? std::tanh(s) : s;
      }
    }
    h = z;
  }
  EXPECT_EQ(offset, p.size());
  return h;
}

const std::vector<std::vector<int>> kArchitectures = {
    {3, 5, 4, 2}, {6, 50, 50, 2}, {4, 1}, {2, 7, 3}, {1, 3, 3, 3, 1}};

TEST(Mlp, SizesAndParameterCount) {
  for (const auto& sizes : kArchitectures) {
    const Mlp mlp(sizes);
    EXPECT_EQ(mlp.sizes(), sizes);
    EXPECT_EQ(mlp.inputs(), sizes.front());
    EXPECT_EQ(mlp.outputs(), sizes.back());
    EXPECT_EQ(mlp.num_parameters(), ExpectedParameters(sizes));
  }
  EXPECT_EQ(Mlp({3, 5, 4, 2}).num_parameters(), 3 * 5 + 5 + 5 * 4 + 4 + 4 * 2 + 2);
  EXPECT_EQ(Mlp({6, 50, 50, 2}).num_parameters(), 6 * 50 + 50 + 50 * 50 + 50 + 50 * 2 + 2);
}

TEST(Mlp, BlockColumnsFitTheStatedWorkspace) {
  for (const auto& sizes : kArchitectures) {
    const Mlp mlp(sizes);
    int width = 0;
    for (int s : sizes) width += s;
    const int block = mlp.BlockColumns();
    EXPECT_EQ(block % 8, 0);
    EXPECT_GE(block, 32);
    EXPECT_LE(2 * 8 * width * static_cast<long>(block), 512 * 1024);
    EXPECT_GT(2 * 8 * width * static_cast<long>(block + 8), 512 * 1024);
  }
  EXPECT_EQ(Mlp({6, 50, 50, 2}).BlockColumns(), 296);
}

TEST(Mlp, WeightIndicesAreTheWeightsOfTheDocumentedLayout) {
  for (const auto& sizes : kArchitectures) {
    const Mlp mlp(sizes);
    std::vector<int> expected;
    int offset = 0;
    for (size_t l = 1; l < sizes.size(); ++l) {
      for (int k = 0; k < sizes[l] * sizes[l - 1]; ++k) expected.push_back(offset + k);
      offset += sizes[l] * sizes[l - 1] + sizes[l];
    }
    EXPECT_EQ(mlp.weight_indices(), expected);
  }
}

TEST(Mlp, ForwardMatchesAHandComputedNetwork) {
  // {2, 2, 1}: W1 = [[1, 2], [3, 4]] (column-major 1, 3, 2, 4), b1 = (0.5, -0.5),
  // W2 = [5, 6], b2 = 0.25.
  const Mlp mlp({2, 2, 1});
  ASSERT_EQ(mlp.num_parameters(), 9);
  Eigen::VectorXd p(9);
  p << 1, 3, 2, 4, 0.5, -0.5, 5, 6, 0.25;
  Eigen::MatrixXd x(2, 2);
  x << 0.1, -0.3, 0.2, 0.7;
  Mlp::Workspace ws;
  Eigen::MatrixXd y;
  mlp.Forward(p, x, &ws, &y);
  ASSERT_EQ(y.rows(), 1);
  ASSERT_EQ(y.cols(), 2);
  for (int k = 0; k < 2; ++k) {
    const double a = x(0, k), b = x(1, k);
    const double expected =
        5 * std::tanh(1 * a + 2 * b + 0.5) + 6 * std::tanh(3 * a + 4 * b - 0.5) + 0.25;
    EXPECT_NEAR(y(0, k), expected, 1e-14) << "column " << k;
  }
  // Random architectures against our reference implementation of the layout.
  std::mt19937 rng(7);
  for (const auto& sizes : kArchitectures) {
    SCOPED_TRACE(testing::Message() << "architecture with " << sizes.size() << " layers, first "
                                    << sizes[0] << ", second " << sizes[1]);
    const Mlp net(sizes);
    const Eigen::VectorXd params = RandomVector(net.num_parameters(), rng, 0.5);
    const Eigen::MatrixXd in = RandomMatrix(net.inputs(), 5, rng);
    Mlp::Workspace w;
    Eigen::MatrixXd out;
    net.Forward(params, in, &w, &out);
    const Eigen::MatrixXd ref = ReferenceForward(sizes, params, in);
    ASSERT_EQ(out.rows(), ref.rows());
    ASSERT_EQ(out.cols(), ref.cols());
    EXPECT_LE((out - ref).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, ref.cwiseAbs().maxCoeff()));
  }
}

TEST(Mlp, InitialParametersAreSeededGlorotWithZeroBiases) {
  for (const auto& sizes : kArchitectures) {
    const Mlp mlp(sizes);
    const Eigen::VectorXd a = mlp.InitialParameters(11);
    const Eigen::VectorXd b = mlp.InitialParameters(11);
    const Eigen::VectorXd c = mlp.InitialParameters(12);
    ASSERT_EQ(a.size(), mlp.num_parameters());
    EXPECT_EQ(a, b) << "not deterministic for a seed";
    EXPECT_NE(a, c) << "the seed has no effect";
    const std::set<int> weights(mlp.weight_indices().begin(), mlp.weight_indices().end());
    int offset = 0;
    for (size_t l = 1; l < sizes.size(); ++l) {
      const double bound = std::sqrt(6.0 / (sizes[l] + sizes[l - 1]));
      const int nw = sizes[l] * sizes[l - 1];
      double max_abs = 0.0;
      for (int k = 0; k < nw; ++k) {
        EXPECT_TRUE(weights.count(offset + k));
        EXPECT_LE(std::abs(a(offset + k)), bound) << "weight " << offset + k;
        max_abs = std::max(max_abs, std::abs(a(offset + k)));
      }
      if (nw >= 20) {
        EXPECT_GT(max_abs, 0.5 * bound) << "layer " << l << " looks not Glorot-uniform";
      }
      offset += nw;
      for (int k = 0; k < sizes[l]; ++k) {
        EXPECT_FALSE(weights.count(offset + k));
        EXPECT_EQ(a(offset + k), 0.0) << "bias " << offset + k << " of layer " << l;
        EXPECT_EQ(c(offset + k), 0.0) << "bias " << offset + k << " of layer " << l;
      }
      offset += sizes[l];
    }
    EXPECT_EQ(offset, mlp.num_parameters());
  }
}

// L(p) = sum(dl_dy .* Forward(p, X)).
double WeightedOutput(const Mlp& mlp, const Eigen::VectorXd& p, const Eigen::MatrixXd& x,
                      const Eigen::MatrixXd& dl_dy) {
  Mlp::Workspace ws;
  Eigen::MatrixXd y;
  mlp.Forward(p, x, &ws, &y);
  return (dl_dy.array() * y.array()).sum();
}

TEST(Mlp, BackwardMatchesCentralFiniteDifferences) {
  std::mt19937 rng(2024);
  for (const auto& sizes : kArchitectures) {
    for (int trial = 0; trial < 2; ++trial) {
      SCOPED_TRACE(testing::Message() << "inputs " << sizes.front() << ", " << sizes.size()
                                      << " layers, trial " << trial);
      const Mlp mlp(sizes);
      const int columns = 7;
      const Eigen::VectorXd p = RandomVector(mlp.num_parameters(), rng, trial == 0 ? 0.4 : 1.0);
      const Eigen::MatrixXd x = RandomMatrix(mlp.inputs(), columns, rng);
      const Eigen::MatrixXd dl_dy = RandomMatrix(mlp.outputs(), columns, rng);
      Mlp::Workspace ws;
      Eigen::MatrixXd y;
      mlp.Forward(p, x, &ws, &y);
      Eigen::VectorXd g = Eigen::VectorXd::Zero(mlp.num_parameters());
      mlp.Backward(p, dl_dy, &ws, g);

      Eigen::VectorXd fd(mlp.num_parameters());
      const double h = 1e-5;
      Eigen::VectorXd q = p;
      for (int j = 0; j < mlp.num_parameters(); ++j) {
        q(j) = p(j) + h;
        const double plus = WeightedOutput(mlp, q, x, dl_dy);
        q(j) = p(j) - h;
        const double minus = WeightedOutput(mlp, q, x, dl_dy);
        q(j) = p(j);
        fd(j) = (plus - minus) / (2 * h);
      }
      const double scale = fd.cwiseAbs().maxCoeff();
      ASSERT_GT(scale, 1e-3);
      int bad = 0;
      double worst = 0.0;
      for (int j = 0; j < mlp.num_parameters(); ++j) {
        const double err = std::abs(g(j) - fd(j));
        const double tol = 1e-6 * std::max(std::abs(fd(j)), 1e-2 * scale);
        worst = std::max(worst, err / std::max(std::abs(fd(j)), 1e-2 * scale));
        if (err > tol && ++bad <= 5) {
          ADD_FAILURE() << "parameter " << j << ": backward " << g(j) << ", finite differences "
                        << fd(j);
        }
      }
      EXPECT_EQ(bad, 0) << "worst relative error " << worst;

      // Backward accumulates into the gradient (+=), and the workspace can be reused.
      Eigen::VectorXd twice = g;
      mlp.Forward(p, x, &ws, &y);
      mlp.Backward(p, dl_dy, &ws, twice);
      EXPECT_LE((twice - 2 * g).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, scale));
    }
  }
}

TEST(Mlp, ForwardWithInputDerivativesMatchesForwardAndFiniteDifferences) {
  std::mt19937 rng(99);
  for (const auto& sizes : kArchitectures) {
    const Mlp mlp(sizes);
    for (int trial = 0; trial < 3; ++trial) {
      const Eigen::VectorXd p = RandomVector(mlp.num_parameters(), rng, 0.5 + 0.5 * trial);
      const Eigen::VectorXd x = RandomVector(mlp.inputs(), rng);
      const int input = static_cast<int>(rng() % mlp.inputs());
      SCOPED_TRACE(testing::Message() << "inputs " << sizes.front() << ", " << sizes.size()
                                      << " layers, trial " << trial << ", input " << input);
      const int n = mlp.outputs();
      Eigen::VectorXd y(n), dy(n), ddy(n);
      mlp.ForwardWithInputDerivatives(p, x, input, y, dy, ddy);

      // y is Forward's column.
      Mlp::Workspace ws;
      Eigen::MatrixXd yf;
      mlp.Forward(p, x, &ws, &yf);
      ASSERT_EQ(yf.cols(), 1);
      EXPECT_LE((y - yf.col(0)).cwiseAbs().maxCoeff(),
                1e-13 * std::max(1.0, yf.cwiseAbs().maxCoeff()));

      auto value_at = [&](double shift) {
        Eigen::VectorXd xs = x;
        xs(input) += shift;
        Eigen::MatrixXd out;
        mlp.Forward(p, xs, &ws, &out);
        return Eigen::VectorXd(out.col(0));
      };
      auto derivative_at = [&](double shift) {
        Eigen::VectorXd xs = x;
        xs(input) += shift;
        Eigen::VectorXd a(n), b(n), c(n);
        mlp.ForwardWithInputDerivatives(p, xs, input, a, b, c);
        return b;
      };
      const double h1 = 1e-5, h2 = 1e-4;
      const Eigen::VectorXd fd_dy = (value_at(h1) - value_at(-h1)) / (2 * h1);
      const Eigen::VectorXd fd_ddy = (value_at(h2) - 2 * y + value_at(-h2)) / (h2 * h2);
      const Eigen::VectorXd fd_ddy_from_dy = (derivative_at(h1) - derivative_at(-h1)) / (2 * h1);
      const double dy_scale = std::max(1.0, dy.cwiseAbs().maxCoeff());
      const double ddy_scale = std::max(1.0, ddy.cwiseAbs().maxCoeff());
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(dy(i), fd_dy(i), 1e-7 * dy_scale) << "output " << i;
        EXPECT_NEAR(ddy(i), fd_ddy(i), 1e-5 * ddy_scale) << "output " << i;
        EXPECT_NEAR(ddy(i), fd_ddy_from_dy(i), 1e-7 * ddy_scale) << "output " << i;
      }
      // Derivatives in the other inputs: a different input gives a different dy (for a
      // network that depends on it).
      if (mlp.inputs() > 1) {
        const int other = (input + 1) % mlp.inputs();
        Eigen::VectorXd y2(n), dy2(n), ddy2(n);
        mlp.ForwardWithInputDerivatives(p, x, other, y2, dy2, ddy2);
        EXPECT_EQ(y2, y);
        EXPECT_GT((dy2 - dy).cwiseAbs().maxCoeff(), 1e-8);
      }
    }
  }
}

// The batched forward mode along one input (the planner's path): at every point of a batch the
// outputs and their t-derivatives are the one-point forward mode's at x with x(input) =
// (t - shift) gain, its derivatives times gain and gain^2; batches of any size, including the
// tails of the vector kernels, and a workspace reused across sizes.
TEST(Mlp, ForwardAlongInputMatchesTheOnePointForwardMode) {
  std::mt19937 rng(7);
  for (const auto& sizes : kArchitectures) {
    const Mlp mlp(sizes);
    const Eigen::VectorXd p = RandomVector(mlp.num_parameters(), rng, 0.8);
    const Eigen::VectorXd x = RandomVector(mlp.inputs(), rng);
    const int input = static_cast<int>(rng() % mlp.inputs());
    const double shift = 0.3, gain = 1.7;
    Eigen::VectorXd base(sizes[1]);
    mlp.FirstLayerBase(p, x, input, base);
    Mlp::ForwardModeWorkspace ws = mlp.MakeForwardModeWorkspace(13);
    for (int count : {13, 1, 4, 5, 8}) {
      SCOPED_TRACE(testing::Message() << "inputs " << sizes.front() << ", " << sizes.size()
                                      << " layers, input " << input << ", count " << count);
      std::vector<double> t(count);
      for (int g = 0; g < count; ++g) t[g] = -1.0 + 0.37 * g;
      mlp.ForwardAlongInput(p, base, input, shift, gain, t.data(), count, &ws);
      const Eigen::MatrixXd& out = ws.layers.back();
      ASSERT_EQ(out.rows(), mlp.outputs());
      const int n = mlp.outputs();
      for (int g = 0; g < count; ++g) {
        Eigen::VectorXd xg = x;
        xg(input) = (t[g] - shift) * gain;
        Eigen::VectorXd y(n), dy(n), ddy(n);
        mlp.ForwardWithInputDerivatives(p, xg, input, y, dy, ddy);
        const double scale = 1.0 + y.cwiseAbs().maxCoeff() + dy.cwiseAbs().maxCoeff() * gain +
                             ddy.cwiseAbs().maxCoeff() * gain * gain;
        EXPECT_LE((out.col(g) - y).cwiseAbs().maxCoeff(), 1e-13 * scale) << "point " << g;
        EXPECT_LE((out.col(count + g) - gain * dy).cwiseAbs().maxCoeff(), 1e-13 * scale);
        EXPECT_LE((out.col(2 * count + g) - gain * gain * ddy).cwiseAbs().maxCoeff(),
                  1e-13 * scale);
      }
    }
  }
}

// The single-precision forward mode (params rounded to float) against the double one: the
// same outputs and t-derivatives up to float rounding through the layers.
TEST(Mlp, ForwardAlongInputInFloatMatchesTheDoubleOne) {
  std::mt19937 rng(8);
  for (const auto& sizes : kArchitectures) {
    const Mlp mlp(sizes);
    const Eigen::VectorXd p = RandomVector(mlp.num_parameters(), rng, 0.8);
    const Eigen::VectorXf pf = p.cast<float>();
    const Eigen::VectorXd x = RandomVector(mlp.inputs(), rng);
    Eigen::VectorXd base(sizes[1]);
    mlp.FirstLayerBase(p, x, 0, base);
    Mlp::ForwardModeWorkspace wd = mlp.MakeForwardModeWorkspace(13);
    Mlp::ForwardModeWorkspace wf = mlp.MakeForwardModeWorkspace(13, true);
    for (int count : {13, 1, 5}) {
      SCOPED_TRACE(testing::Message() << sizes.size() << " layers, count " << count);
      std::vector<double> t(count);
      for (int g = 0; g < count; ++g) t[g] = -1.0 + 0.37 * g;
      mlp.ForwardAlongInput(p, base, 0, 0.3, 1.7, t.data(), count, &wd);
      mlp.ForwardAlongInput(p, base, 0, 0.3, 1.7, t.data(), count, &wf, pf.data());
      const Eigen::MatrixXd d = wd.layers.back().leftCols(3 * count);
      const Eigen::MatrixXd f = wf.layers.back().leftCols(3 * count);
      const double scale = 1.0 + d.cwiseAbs().maxCoeff();
      EXPECT_LE((d - f).cwiseAbs().maxCoeff(), 1e-5 * scale);
      EXPECT_GT((d - f).cwiseAbs().maxCoeff(), 0.0);  // float really ran
    }
  }
}

// The taped forward mode (training on the outputs' input derivatives): its outputs and
// derivatives are the one-point forward mode's, the derivatives scaled by gain and gain^2.
TEST(Mlp, TapedForwardModeIsTheForwardMode) {
  std::mt19937 rng(31);
  for (const auto& sizes : kArchitectures) {
    const Mlp mlp(sizes);
    const Eigen::VectorXd p = RandomVector(mlp.num_parameters(), rng, 0.8);
    const int input = static_cast<int>(rng() % mlp.inputs()), count = 5;
    const double gain = 1.3;
    const Eigen::MatrixXd x = RandomMatrix(mlp.inputs(), count, rng);
    Mlp::AlongInputTape tape;
    mlp.ForwardAlongInputTaped(p, x, input, gain, &tape);
    const Eigen::MatrixXd& out = tape.a.back();
    ASSERT_EQ(out.rows(), mlp.outputs());
    ASSERT_EQ(out.cols(), 3 * count);
    const int n = mlp.outputs();
    for (int g = 0; g < count; ++g) {
      SCOPED_TRACE(testing::Message()
                   << "inputs " << sizes.front() << ", " << sizes.size() << " layers, point " << g);
      Eigen::VectorXd y(n), dy(n), ddy(n);
      mlp.ForwardWithInputDerivatives(p, x.col(g), input, y, dy, ddy);
      const double scale = std::max(1.0, ddy.cwiseAbs().maxCoeff() * gain * gain);
      EXPECT_LE((out.col(g) - y).cwiseAbs().maxCoeff(), 1e-13 * scale);
      EXPECT_LE((out.col(count + g) - gain * dy).cwiseAbs().maxCoeff(), 1e-13 * scale);
      EXPECT_LE((out.col(2 * count + g) - gain * gain * ddy).cwiseAbs().maxCoeff(), 1e-13 * scale);
    }
  }
}

// L(p) = sum(dl .* [y | y' | y'']) of the taped forward mode.
double WeightedAlongInput(const Mlp& mlp, const Eigen::VectorXd& p, const Eigen::MatrixXd& x,
                          int input, double gain, const Eigen::MatrixXd& dl) {
  Mlp::AlongInputTape tape;
  mlp.ForwardAlongInputTaped(p, x, input, gain, &tape);
  return (dl.array() * tape.a.back().array()).sum();
}

// The reverse through the forward mode against central finite differences of the parameters,
// seeds on each of the three blocks alone and on all together, and its accumulation (+=).
TEST(Mlp, BackwardAlongInputMatchesCentralFiniteDifferences) {
  std::mt19937 rng(2025);
  for (const auto& sizes : kArchitectures) {
    for (int block = 0; block < 4; ++block) {  // 0..2: y, y', y'' alone; 3: all three
      SCOPED_TRACE(testing::Message() << "inputs " << sizes.front() << ", " << sizes.size()
                                      << " layers, seed block " << block);
      const Mlp mlp(sizes);
      const int count = 4, input = static_cast<int>(rng() % mlp.inputs());
      const double gain = 0.7;
      const Eigen::VectorXd p = RandomVector(mlp.num_parameters(), rng, 0.6);
      const Eigen::MatrixXd x = RandomMatrix(mlp.inputs(), count, rng);
      Eigen::MatrixXd dl = RandomMatrix(mlp.outputs(), 3 * count, rng);
      for (int b = 0; b < 3; ++b) {
        if (block < 3 && b != block) dl.middleCols(b * count, count).setZero();
      }
      Mlp::AlongInputTape tape;
      mlp.ForwardAlongInputTaped(p, x, input, gain, &tape);
      Eigen::VectorXd g = Eigen::VectorXd::Zero(mlp.num_parameters());
      mlp.BackwardAlongInput(p, dl, &tape, g);
      if (sizes.size() == 2 && block == 2) {  // a linear network has y'' = 0 for any parameters
        EXPECT_EQ(g.cwiseAbs().maxCoeff(), 0.0);
        continue;
      }

      Eigen::VectorXd fd(mlp.num_parameters());
      const double h = 1e-5;
      Eigen::VectorXd q = p;
      for (int j = 0; j < mlp.num_parameters(); ++j) {
        q(j) = p(j) + h;
        const double plus = WeightedAlongInput(mlp, q, x, input, gain, dl);
        q(j) = p(j) - h;
        const double minus = WeightedAlongInput(mlp, q, x, input, gain, dl);
        q(j) = p(j);
        fd(j) = (plus - minus) / (2 * h);
      }
      const double scale = fd.cwiseAbs().maxCoeff();
      ASSERT_GT(scale, 1e-3);
      int bad = 0;
      for (int j = 0; j < mlp.num_parameters(); ++j) {
        const double err = std::abs(g(j) - fd(j));
        if (err > 1e-6 * std::max(std::abs(fd(j)), 1e-2 * scale) && ++bad <= 5) {
          ADD_FAILURE() << "parameter " << j << ": reverse " << g(j) << ", finite differences "
                        << fd(j);
        }
      }
      EXPECT_EQ(bad, 0);
      Eigen::VectorXd twice = g;
      mlp.ForwardAlongInputTaped(p, x, input, gain, &tape);
      mlp.BackwardAlongInput(p, dl, &tape, twice);
      EXPECT_LE((twice - 2 * g).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, scale));
    }
  }
}

}  // namespace
}  // namespace ecotraj::learning
