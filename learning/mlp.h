// A fully connected tanh network with a linear output layer, on a flat parameter vector (so
// Ceres can optimise it directly).
//
// Layer l maps h_{l-1} (in_l values) to z_l = W_l h_{l-1} + b_l, h_l = tanh(z_l) for hidden
// layers and y = z_L for the output. Parameters, layer by layer: W_l (out_l x in_l, column-major),
// then b_l (out_l). Batched evaluation takes inputs as columns (d x N); a Workspace keeps the
// activations for the backward pass, so repeated evaluations of the same N allocate nothing once
// sized. For large N, evaluate in blocks of BlockColumns() columns (Forward and Backward on each
// block, the gradient accumulating): a block's activations then stay in the core's cache.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace ecotraj::learning {

class Mlp {
 public:
  /// sizes = {inputs, hidden..., outputs}; at least {inputs, outputs}.
  explicit Mlp(std::vector<int> sizes);

  const std::vector<int>& sizes() const { return sizes_; }
  int inputs() const { return sizes_.front(); }
  int outputs() const { return sizes_.back(); }
  int num_parameters() const { return num_parameters_; }
  /// Indices of the weight entries (not biases) in the parameter vector, for weight decay.
  const std::vector<int>& weight_indices() const { return weight_indices_; }

  /// Glorot-uniform weights, zero biases, from a seed.
  Eigen::VectorXd InitialParameters(unsigned seed) const;

  struct Workspace {
    std::vector<Eigen::MatrixXd> h;  ///< h[0] = inputs, h[l] = layer l's output
    std::vector<Eigen::MatrixXd> delta;
  };

  /// Y = network(X) for the columns of X (inputs x N); Y is outputs x N.
  void Forward(const Eigen::Ref<const Eigen::VectorXd>& params,
               const Eigen::Ref<const Eigen::MatrixXd>& x, Workspace* ws, Eigen::MatrixXd* y) const;

  /// After Forward on the same workspace: gradient += d(sum of dl_dy . Y)/d params, i.e. the
  /// parameter gradient of any loss whose derivative with respect to Y is dl_dy (outputs x N).
  void Backward(const Eigen::Ref<const Eigen::VectorXd>& params,
                const Eigen::Ref<const Eigen::MatrixXd>& dl_dy, Workspace* ws,
                Eigen::Ref<Eigen::VectorXd> gradient) const;

  /// Columns per block for blocked evaluation: the activations and back-propagated errors of a
  /// block (2 x sum of the layer sizes x columns doubles) take about 512 KiB; a multiple of 8,
  /// at least 32.
  int BlockColumns() const;

  /// One input x: outputs y and their first and second derivatives with respect to input
  /// `input` (forward-mode), e.g. the normalised time xi. Allocates; the batched form below
  /// does not.
  void ForwardWithInputDerivatives(const Eigen::Ref<const Eigen::VectorXd>& params,
                                   const Eigen::Ref<const Eigen::VectorXd>& x, int input,
                                   Eigen::Ref<Eigen::VectorXd> y, Eigen::Ref<Eigen::VectorXd> dy,
                                   Eigen::Ref<Eigen::VectorXd> ddy) const;

  /// Buffers of the batched forward mode: per layer l = 1..L a sizes[l] x 3 capacity matrix
  /// [z | dz | ddz] (count columns each), for hidden layers overwritten in place by
  /// [h | dh | ddh], h = tanh z.
  /// With single precision (float32), layers_f holds the same in float for every layer and
  /// only the output layer's result is in double (layers.back()).
  struct ForwardModeWorkspace {
    std::vector<Eigen::MatrixXd> layers;
    std::vector<Eigen::MatrixXf> layers_f;
    int capacity = 0;
  };
  ForwardModeWorkspace MakeForwardModeWorkspace(int capacity, bool float32 = false) const;

  /// The first layer's part from every input but `input`: base = b_1 + sum_{j != input}
  /// W_1[:, j] x_j (sizes[1] entries, summed in increasing j); x(input) is not read.
  void FirstLayerBase(const Eigen::Ref<const Eigen::VectorXd>& params,
                      const Eigen::Ref<const Eigen::VectorXd>& x, int input,
                      Eigen::Ref<Eigen::VectorXd> base) const;

  /// Batched forward mode along one input: the network at `count` points that share every input
  /// but `input` (through `base`, FirstLayerBase), where that input is x_g = (t_g - shift) gain,
  /// with the outputs' first two derivatives with respect to t (gain = 1 / scale normalises t,
  /// and the derivatives come out in t's units). Every layer is one product of the three blocks
  /// (matmul.h's kernels). Result in ws->layers.back() (outputs x 3 capacity): columns
  /// [0, count) the outputs, [count, 2 count) d/dt, [2 count, 3 count) d2/dt2. count <=
  /// ws->capacity; allocates nothing.
  ///
  /// params_f (optional): the parameters rounded to float (num_parameters() entries); then the
  /// layers run in single precision (matmul.h's float kernels) from the first layer's
  /// pre-activations, computed in double and rounded, and the output layer's bias is added in
  /// double. Needs a workspace made with float32.
  ///
  /// derivatives = false (double precision only; the float path ignores it): only the outputs,
  /// columns [0, count), are computed (a third of the work); the derivative columns are left as
  /// they were. The outputs are those of the full pass.
  void ForwardAlongInput(const Eigen::Ref<const Eigen::VectorXd>& params,
                         const Eigen::Ref<const Eigen::VectorXd>& base, int input, double shift,
                         double gain, const double* t, int count, ForwardModeWorkspace* ws,
                         const float* params_f = nullptr, bool derivatives = true) const;

  /// The forward mode along one input kept for its reverse: training on the outputs' first
  /// two derivatives with respect to an input t (e.g. an energy of the trajectory the outputs
  /// describe). The network at the columns of x (inputs x count, already normalised), with
  /// dx/dt = gain e_input (the other inputs fixed, d2x/dt2 = 0). a[l] = [h | h' | h''] of layer
  /// l (' = d/dt; a[0] = [x | gain e_input | 0], a[L] = [y | y' | y''], outputs x 3 count);
  /// dz[l] = [z' | z''] of hidden layer l's pre-activations (the reverse needs them).
  struct AlongInputTape {
    std::vector<Eigen::MatrixXd> a, dz, seed;
  };
  /// Fills `tape` (resizing its matrices; nothing once sized for this count). The outputs and
  /// derivatives are ForwardAlongInput's to rounding.
  void ForwardAlongInputTaped(const Eigen::Ref<const Eigen::VectorXd>& params,
                              const Eigen::Ref<const Eigen::MatrixXd>& x, int input, double gain,
                              AlongInputTape* tape) const;
  /// After ForwardAlongInputTaped on the same tape: gradient += d(sum(dl . [y | y' | y'']))/d
  /// params, dl (outputs x 3 count) the derivative of a loss with respect to the outputs and
  /// their t-derivatives (reverse mode through the forward mode).
  void BackwardAlongInput(const Eigen::Ref<const Eigen::VectorXd>& params,
                          const Eigen::Ref<const Eigen::MatrixXd>& dl, AlongInputTape* tape,
                          Eigen::Ref<Eigen::VectorXd> gradient) const;

 private:
  // Layers 1..L of the forward mode from the first layer's [z | dz | ddz] in ws->layers[0].
  // derivatives = false: the value blocks alone.
  void ForwardModeLayers(const Eigen::Ref<const Eigen::VectorXd>& params, int count,
                         ForwardModeWorkspace* ws, bool derivatives = true) const;
  // The same in float from ws->layers_f[0]; the output into ws->layers.back() in double.
  void ForwardModeLayersFloat(const Eigen::Ref<const Eigen::VectorXd>& params,
                              const float* params_f, int count, ForwardModeWorkspace* ws) const;

  std::vector<int> sizes_;
  std::vector<int> weight_offset_, bias_offset_;
  std::vector<int> weight_indices_;
  int num_parameters_ = 0;
};

}  // namespace ecotraj::learning
