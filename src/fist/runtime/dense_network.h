#pragma once
// Plain float inference for the small MLPs of a trained policy, for the control loop: weights
// exported once from the torch modules (BatchNorm folded into the preceding linear layer), then
// each forward pass is a few fused multiply-add loops into caller-provided scratch memory, with no
// allocation and none of torch's per-operator overhead (which dominates at batch 1).
#include <cstdint>
#include <vector>

namespace fist {

enum class Activation : uint8_t { None, Relu, LeakyRelu };

struct DenseLayer {
  int64_t in = 0, out = 0;
  std::vector<float> weight_t;  // [in, out]: transposed, so the inner loop runs over outputs
  std::vector<uint16_t> weight_t_half;  // the same in IEEE half precision, when the network uses it
  std::vector<float> bias;      // [out]
  Activation activation = Activation::None;
  float leaky_slope = 0.2f;
};

class DenseNetwork {
 public:
  // `weight` is [out, in] row-major as torch stores it.
  void add_layer(int64_t in, int64_t out, const float* weight, const float* bias, Activation activation,
                 float leaky_slope = 0.2f);
  bool empty() const { return layers_.empty(); }
  int64_t input_dim() const { return layers_.empty() ? 0 : layers_.front().in; }
  int64_t output_dim() const { return layers_.empty() ? 0 : layers_.back().out; }
  int64_t max_width() const;
  // Stores the weights in IEEE half precision (biases and arithmetic stay float32): half the bytes
  // to stream per step, for control loops where the networks do not stay in cache. Weights change
  // by at most 2^-11 relative (values beyond the half range, ~65504, are refused).
  void use_half_precision_weights();
  bool half_precision_weights() const { return half_; }
  // Bytes of weights and biases.
  int64_t parameter_bytes() const;
  // Floats of scratch that forward() needs for `rows` rows.
  int64_t scratch_floats(int64_t rows) const { return 2 * rows * max_width(); }
  // x [rows, input_dim] -> y [rows, output_dim]. `scratch` holds scratch_floats(rows) floats;
  // y may not alias x or scratch.
  void forward(const float* x, int64_t rows, float* y, float* scratch) const;
  const std::vector<DenseLayer>& layers() const { return layers_; }

 private:
  std::vector<DenseLayer> layers_;
  bool half_ = false;
};

}  // namespace fist
