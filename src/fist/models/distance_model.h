#pragma once
// The contrastive distance of FIST (appendix A.1; docs/design.md, Contrastive distance): an encoder h(s) trained with InfoNCE
// through a bilinear score h(s)^T W h(s+), then d(s, s') = ||h(s) - h(s')||^2 at evaluation (W unused).
#include <torch/torch.h>

namespace fist {

struct DistanceModelConfig {
  int64_t state_dim = 4;
  int64_t hidden_dim = 128;
  int64_t hidden_layers = 2;  // S -> 128 -> 128 -> embed: two hidden layers
  int64_t embed_dim = 32;
  static DistanceModelConfig for_state_dim(int64_t state_dim);
  void validate() const;
};

// A batch of (anchor s_t, positive s_t+k) pairs, each [B, S] float32.
struct DistanceBatch {
  torch::Tensor anchors;
  torch::Tensor positives;
};

class DistanceModelImpl : public torch::nn::Module {
 public:
  explicit DistanceModelImpl(const DistanceModelConfig& config);
  // h(s): [N, S] -> [N, embed].
  torch::Tensor embed(const torch::Tensor& states);
  torch::Tensor forward(const torch::Tensor& states) { return embed(states); }
  // logits_ij = h(a_i)^T W h(p_j) - max_j(...): [B, B].
  torch::Tensor logits(const torch::Tensor& anchors, const torch::Tensor& positives);
  // The same from embedded anchors [B, E] and embedded positives [P, E]: [B, P] (data-parallel
  // training scores its anchors against every process's positives).
  torch::Tensor logits_of_embeddings(const torch::Tensor& anchors, const torch::Tensor& positives);
  // InfoNCE: cross-entropy of each row's logits with label i (the other rows' positives are the
  // negatives), mean over rows.
  torch::Tensor infonce_loss(const DistanceBatch& batch);
  // d(s, s') = ||h(s) - h(s')||^2 row by row: [N, S] x [N, S] -> [N].
  torch::Tensor distance(const torch::Tensor& states, const torch::Tensor& others);
  const DistanceModelConfig& config() const { return config_; }

  std::vector<torch::nn::Linear> layers;  // hidden_layers + 1 linears, ReLU between them
  torch::Tensor bilinear;                 // W [embed, embed], initialised uniform in [0, 1)

 private:
  DistanceModelConfig config_;
};
TORCH_MODULE(DistanceModel);

// ||q_i - p_j||^2 for embedded queries [N, E] and an embedded pool [M, E]: [N, M]. The control loop
// embeds the demo pool once and calls this every step.
torch::Tensor squared_distances(const torch::Tensor& queries, const torch::Tensor& pool);

}  // namespace fist
