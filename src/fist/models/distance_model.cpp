#include "fist/models/distance_model.h"

#include "fist/common/error.h"
#include "fist/models/init.h"

namespace fist {

DistanceModelConfig DistanceModelConfig::for_state_dim(int64_t state_dim) {
  DistanceModelConfig c;
  c.state_dim = state_dim;
  return c;
}

void DistanceModelConfig::validate() const {
  if (state_dim < 1 || hidden_dim < 1 || embed_dim < 1 || hidden_layers < 0)
    throw Error("DistanceModelConfig: dims must be >= 1 and hidden_layers >= 0 (state " +
                std::to_string(state_dim) + ", hidden " + std::to_string(hidden_dim) + ", embed " +
                std::to_string(embed_dim) + ", layers " + std::to_string(hidden_layers) + ")");
}

DistanceModelImpl::DistanceModelImpl(const DistanceModelConfig& config) : config_(config) {
  config.validate();
  int64_t width = config.state_dim;
  for (int64_t l = 0; l <= config.hidden_layers; ++l) {
    const int64_t out = l == config.hidden_layers ? config.embed_dim : config.hidden_dim;
    auto layer = register_module("layer" + std::to_string(l), torch::nn::Linear(width, out));
    init_linear(layer);
    layers.push_back(layer);
    width = out;
  }
  bilinear = register_parameter("bilinear", torch::rand({config.embed_dim, config.embed_dim}));
}

torch::Tensor DistanceModelImpl::embed(const torch::Tensor& states) {
  if (states.dim() != 2 || states.size(1) != config_.state_dim)
    throw Error("DistanceModel: expected states [N, " + std::to_string(config_.state_dim) + "]");
  auto h = states;
  for (size_t l = 0; l < layers.size(); ++l) {
    h = layers[l]->forward(h);
    if (l + 1 < layers.size()) h = torch::relu_(h);
  }
  return h;
}

torch::Tensor DistanceModelImpl::logits(const torch::Tensor& anchors, const torch::Tensor& positives) {
  return logits_of_embeddings(embed(anchors), embed(positives));
}

torch::Tensor DistanceModelImpl::logits_of_embeddings(const torch::Tensor& anchors, const torch::Tensor& positives) {
  const auto scores = anchors.mm(bilinear).mm(positives.t());
  // Subtracting the (constant) row max keeps exp() in range; it does not change the loss.
  return scores - std::get<0>(scores.max(1, /*keepdim=*/true)).detach();
}

torch::Tensor DistanceModelImpl::infonce_loss(const DistanceBatch& batch) {
  if (batch.anchors.sizes() != batch.positives.sizes())
    throw Error("DistanceModel: anchors and positives differ in shape");
  const auto l = logits(batch.anchors, batch.positives);
  const auto labels = torch::arange(l.size(0), torch::TensorOptions().dtype(torch::kLong));
  return torch::nn::functional::cross_entropy(l, labels);
}

torch::Tensor DistanceModelImpl::distance(const torch::Tensor& states, const torch::Tensor& others) {
  return (embed(states) - embed(others)).square().sum(1);
}

torch::Tensor squared_distances(const torch::Tensor& queries, const torch::Tensor& pool) {
  // ||q||^2 + ||p||^2 - 2 q.p, clamped at 0 against rounding.
  const auto q2 = queries.square().sum(1, true);
  const auto p2 = pool.square().sum(1).unsqueeze(0);
  return (q2 + p2 - 2.0 * queries.mm(pool.t())).clamp_min(0.0);
}

}  // namespace fist
