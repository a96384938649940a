#pragma once
// The MLP form shared by the skill decoder, inverse skill model and skill prior (docs/design.md, Skill model and losses):
//   Linear(in, hidden) + LeakyReLU,
//   `blocks` x [Linear(hidden, hidden, no bias) + BatchNorm1d(hidden) + LeakyReLU],
//   Linear(hidden, out).
// The block linears have no bias because the BatchNorm that follows would cancel it.
#include <torch/torch.h>

#include <memory>

#include "fist/models/cross_process.h"

namespace fist {

struct BlockMlpConfig {
  int64_t input_dim = 0;
  int64_t hidden_dim = 128;
  int64_t blocks = 3;
  int64_t output_dim = 0;
  double leaky_slope = 0.2;
};

class BlockMlpImpl : public torch::nn::Module {
 public:
  explicit BlockMlpImpl(const BlockMlpConfig& config);
  // x: [N, input_dim] -> [N, output_dim]. BatchNorm uses batch statistics in train mode (N > 1
  // required there) and running statistics in eval mode.
  torch::Tensor forward(const torch::Tensor& x);
  const BlockMlpConfig& config() const { return config_; }
  // With a group, training-mode BatchNorm uses the statistics of every process's rows (data-parallel
  // training); null (the default) uses this process's rows.
  void use_global_batch_statistics(std::shared_ptr<CrossProcess> group) { group_ = std::move(group); }

 private:
  BlockMlpConfig config_;
  std::shared_ptr<CrossProcess> group_;
  torch::nn::Linear input_{nullptr};
  std::vector<torch::nn::Linear> block_linears_;
  std::vector<torch::nn::BatchNorm1d> block_norms_;
  torch::nn::Linear output_{nullptr};
};
TORCH_MODULE(BlockMlp);

// Gives every BlockMlp under `root` (itself included) the group (BlockMlpImpl::use_global_batch_statistics).
void use_global_batch_statistics(torch::nn::Module& root, const std::shared_ptr<CrossProcess>& group);

}  // namespace fist
