#include "fist/models/block_mlp.h"

#include "fist/common/error.h"
#include "fist/models/init.h"

namespace fist {

BlockMlpImpl::BlockMlpImpl(const BlockMlpConfig& config) : config_(config) {
  if (config.input_dim < 1 || config.hidden_dim < 1 || config.output_dim < 1 || config.blocks < 0)
    throw Error("BlockMlp: dims must be positive and blocks >= 0 (input " + std::to_string(config.input_dim) +
                ", hidden " + std::to_string(config.hidden_dim) + ", output " +
                std::to_string(config.output_dim) + ", blocks " + std::to_string(config.blocks) + ")");
  input_ = register_module("input", torch::nn::Linear(config.input_dim, config.hidden_dim));
  init_linear(input_);
  for (int64_t b = 0; b < config.blocks; ++b) {
    auto linear = register_module(
        "block" + std::to_string(b) + "_linear",
        torch::nn::Linear(torch::nn::LinearOptions(config.hidden_dim, config.hidden_dim).bias(false)));
    init_linear(linear);
    block_linears_.push_back(linear);
    block_norms_.push_back(register_module("block" + std::to_string(b) + "_norm",
                                           torch::nn::BatchNorm1d(config.hidden_dim)));
  }
  output_ = register_module("output", torch::nn::Linear(config.hidden_dim, config.output_dim));
  init_linear(output_);
}

torch::Tensor BlockMlpImpl::forward(const torch::Tensor& x) {
  const double slope = config_.leaky_slope;
  // In-place LeakyReLU on fresh outputs: its backward needs only the result (slope >= 0), so
  // this saves one allocation per layer without changing gradients.
  auto h = input_->forward(x);
  torch::leaky_relu_(h, slope);
  for (size_t b = 0; b < block_linears_.size(); ++b) {
    h = block_linears_[b]->forward(h);
    h = group_ && block_norms_[b]->is_training() ? global_batch_norm(h, *block_norms_[b], *group_) : block_norms_[b]->forward(h);
    torch::leaky_relu_(h, slope);
  }
  return output_->forward(h);
}

void use_global_batch_statistics(torch::nn::Module& root, const std::shared_ptr<CrossProcess>& group) {
  if (auto* mlp = root.as<BlockMlpImpl>()) mlp->use_global_batch_statistics(group);
  for (const auto& child : root.modules(/*include_self=*/false))
    if (auto* mlp = child->as<BlockMlpImpl>()) mlp->use_global_batch_statistics(group);
}

}  // namespace fist
