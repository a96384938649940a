#pragma once
// A Gaussian policy over atomic actions, for the paper's baselines: BC+FT's pi(a | s) and Goal-BC's
// q(a_t | s_t, s_t+H) (appendix, the atomic-action ablation). The network is the skill decoder's MLP
// form (block_mlp.h) with a (mu, log sigma) head; training maximises log pi(a | .), and acting uses
// the mean.
#include <torch/torch.h>

#include <string>

#include "fist/models/block_mlp.h"
#include "fist/models/gaussian.h"

namespace fist {

struct ActionPolicyConfig {
  int64_t state_dim = 4;
  int64_t action_dim = 2;
  bool goal_conditioned = false;  // input cat(s_t, s_t+H) instead of s_t
  int64_t hidden_dim = 128;
  int64_t blocks = 3;
  double leaky_slope = 0.2;
  double log_sigma_min = -10.0, log_sigma_max = 2.0;
  int64_t input_dim() const { return goal_conditioned ? 2 * state_dim : state_dim; }
  void validate() const;
};
std::string to_json(const ActionPolicyConfig& config);
// Throws fist::Error naming `source` and the key on a missing or mistyped value.
ActionPolicyConfig action_policy_config_from_json(const std::string& text, const std::string& source);

class ActionPolicyImpl : public torch::nn::Module {
 public:
  explicit ActionPolicyImpl(const ActionPolicyConfig& config);
  // states [N, S] (and goals [N, S] when goal-conditioned; undefined otherwise) -> Gaussian over a.
  DiagonalGaussian forward(const torch::Tensor& states, const torch::Tensor& goals = {});
  // -log pi(a | .) summed over action dims, mean over the batch.
  torch::Tensor nll(const torch::Tensor& states, const torch::Tensor& goals, const torch::Tensor& actions);
  const ActionPolicyConfig& config() const { return config_; }

  BlockMlp mlp{nullptr};

 private:
  ActionPolicyConfig config_;
};
TORCH_MODULE(ActionPolicy);

}  // namespace fist
