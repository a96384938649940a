#pragma once
// The FIST skill model (paper section 3.2, appendix A; docs/design.md, Skill model and losses): an LSTM skill encoder
// q_phi(z | window), a state-conditioned skill decoder pi_theta(a | s, z), the inverse skill dynamics
// model q_psi(z | s_t, s_t+H), and optionally the state-only skill prior p(z | s_t) of the SPiRL
// baseline. Every width and depth is a setting; the defaults are the authors' maze shapes.
#include <torch/torch.h>

#include <string>
#include <utility>
#include <vector>

#include "fist/models/block_mlp.h"
#include "fist/models/gaussian.h"

namespace fist {

// How the prior term trains q_psi (and p(z | s_t)) towards the posterior q_phi.
enum class PriorLoss {
  DetachedNll,  // authors' code: -log q_psi(z~), z~ a posterior sample with no gradient to the encoder
  AnalyticKl,   // paper: KL(q_phi || q_psi) in closed form, q_phi detached (lower variance)
};
const char* prior_loss_name(PriorLoss kind);
PriorLoss prior_loss_from_string(const std::string& name);  // "detached_nll" | "analytic_kl"

// How the KL and prior terms reduce over the Z latent dimensions (docs/design.md, Skill model and
// losses): summed (the density's own value) or averaged (the authors' code, where beta then weighs
// the KL Z times less).
enum class LatentReduction { Sum, Mean };
const char* latent_reduction_name(LatentReduction kind);
LatentReduction latent_reduction_from_string(const std::string& name);  // "sum" | "mean"

struct SkillModelConfig {
  int64_t state_dim = 4;
  int64_t action_dim = 2;
  int64_t latent_dim = 10;          // Z
  int64_t encoder_step_width = 128;  // per-step Linear(S+A, .) feeding the LSTM
  int64_t encoder_hidden = 128;      // LSTM units
  int64_t encoder_embed = 32;        // E: Linear(hidden, E) -> Linear(E, 2Z)
  int64_t decoder_hidden = 128;
  int64_t decoder_blocks = 3;
  int64_t inverse_hidden = 128;
  int64_t inverse_blocks = 6;
  bool with_inverse = true;        // FIST's q_psi(z | s_t, s_t+H)
  // Coordinates of s_t+H the inverse model sees: 0, the whole state (the paper); k, its first k
  // (a maze's x, y), so the target says where to go and not the body's pose on arrival.
  int64_t inverse_goal_dims = 0;
  // The inverse model reads the target minus the current state (over the coordinates it reads), so
  // a target says where to go from here, in the same terms anywhere in a maze.
  bool inverse_goal_relative = false;
  // The networks read the state with its first k coordinates (a maze's x, y) set to 0: a gait is
  // the same anywhere, and skills fine-tuned on a few demos do not tie themselves to the demos'
  // places. The inverse model's relative target still measures the offset from the true position.
  int64_t hidden_state_dims = 0;
  bool with_state_prior = false;   // SPiRL's p(z | s_t)
  int64_t prior_hidden = 128;
  int64_t prior_blocks = 6;
  double leaky_slope = 0.2;
  double log_sigma_min = -10.0;
  double log_sigma_max = 2.0;
  double lstm_forget_bias = 1.0;
  double beta = 1e-2;  // weight of KL(q_phi || N(0, I))
  PriorLoss prior_loss = PriorLoss::DetachedNll;
  LatentReduction latent_reduction = LatentReduction::Mean;  // the authors' form

  // The authors' PointMaze / AntMaze shapes (E 32, 3 decoder blocks, beta 1e-2).
  static SkillModelConfig maze(int64_t state_dim, int64_t action_dim);
  // The authors' Kitchen shapes (E 128, 5 decoder blocks, beta 5e-4).
  static SkillModelConfig kitchen(int64_t state_dim, int64_t action_dim);
  // Coordinates of the look-ahead state the inverse model reads (inverse_goal_dims, or all).
  int64_t inverse_goal_size() const { return inverse_goal_dims > 0 ? inverse_goal_dims : state_dim; }
  // Throws fist::Error naming the first setting out of range.
  void validate() const;
};

// A batch of windows: states [B, H+1, S] (s_t .. s_t+H), actions [B, H, A] (a_t .. a_t+H-1), float32.
struct SkillBatch {
  torch::Tensor states;
  torch::Tensor actions;
  int64_t size() const { return states.size(0); }
  int64_t horizon() const { return actions.size(1); }
};

// q_phi(z | s_t, a_t, ..., s_t+H-1, a_t+H-1).
class SkillEncoderImpl : public torch::nn::Module {
 public:
  explicit SkillEncoderImpl(const SkillModelConfig& config);
  // states [B, T, S] with T >= H (only the first H are read), actions [B, H, A].
  DiagonalGaussian forward(const torch::Tensor& states, const torch::Tensor& actions);

  torch::nn::Linear step_embed{nullptr};
  torch::nn::LSTM lstm{nullptr};
  torch::nn::Linear output{nullptr};
  torch::nn::Linear head{nullptr};

 private:
  SkillModelConfig config_;
};
TORCH_MODULE(SkillEncoder);

// pi_theta(a | s, z), deterministic.
class SkillDecoderImpl : public torch::nn::Module {
 public:
  explicit SkillDecoderImpl(const SkillModelConfig& config);
  // states [N, S], z [N, Z] -> actions [N, A]. The control loop calls this in eval mode.
  torch::Tensor forward(const torch::Tensor& states, const torch::Tensor& z);
  // states [B, T, S], z [B, Z] -> actions [B, T, A]: z is shared by every step of its window.
  // BatchNorm sees all B*T rows as one batch, as in the authors' code.
  torch::Tensor decode_window(const torch::Tensor& states, const torch::Tensor& z);

  BlockMlp mlp{nullptr};

 private:
  int64_t hidden_dims_;
};
TORCH_MODULE(SkillDecoder);

// q_psi(z | s_t, s_t+H): input cat(s_t, s_t+H).
class InverseSkillModelImpl : public torch::nn::Module {
 public:
  explicit InverseSkillModelImpl(const SkillModelConfig& config);
  // start [N, S], goal [N, S] -> Gaussian over z [N, Z].
  DiagonalGaussian forward(const torch::Tensor& start, const torch::Tensor& goal);

  BlockMlp mlp{nullptr};

 private:
  double log_sigma_min_, log_sigma_max_;
  int64_t goal_dims_;  // coordinates of the goal state read
  bool relative_;      // read as goal - start
  int64_t hidden_dims_;
};
TORCH_MODULE(InverseSkillModel);

// p(z | s_t) of the SPiRL baseline: the inverse model's form conditioned on s_t alone.
class SkillPriorImpl : public torch::nn::Module {
 public:
  explicit SkillPriorImpl(const SkillModelConfig& config);
  DiagonalGaussian forward(const torch::Tensor& state);

  BlockMlp mlp{nullptr};

 private:
  double log_sigma_min_, log_sigma_max_;
  int64_t hidden_dims_;
};
TORCH_MODULE(SkillPrior);

// Everything one forward pass over a batch produces (for losses, tests and diagnostics).
struct SkillForward {
  DiagonalGaussian posterior;        // q_phi, [B, Z]
  torch::Tensor z;                   // reparameterised sample of the posterior, [B, Z]
  torch::Tensor reconstruction;      // decoder actions, [B, H, A]
  DiagonalGaussian inverse;          // q_psi(z | s_t, s_t+H); undefined tensors without the inverse
  DiagonalGaussian state_prior;      // p(z | s_t); undefined tensors without the prior
};

// The loss terms, each a scalar tensor. Reductions:
//   rec   = 0.5 * squared error, mean over all B*H*A elements (unit-variance Gaussian NLL up to a constant);
//   kl    = KL(q_phi || N(0, I)) summed (or averaged: latent_reduction) over latent dims, mean over the batch;
//   inverse_prior / state_prior = the PriorLoss term, reduced over latent dims the same way, mean over the batch
//           (DetachedNll includes the 0.5 log 2 pi constant of the density);
//   total = rec + beta * kl + inverse_prior + state_prior (absent terms are skipped).
struct SkillLosses {
  torch::Tensor total, rec, kl, inverse_prior, state_prior;
  // (name, scalar) for logging; absent terms are left out.
  std::vector<std::pair<std::string, double>> values() const;
};

class SkillModelImpl : public torch::nn::Module {
 public:
  explicit SkillModelImpl(const SkillModelConfig& config);
  SkillForward forward(const SkillBatch& batch);
  SkillLosses loss(const SkillBatch& batch);
  SkillLosses loss(const SkillBatch& batch, const SkillForward& out) const;
  const SkillModelConfig& config() const { return config_; }
  // Data-parallel training: the posterior sample's noise is the global batch's (this process's rows
  // of noise drawn for every process's rows, so the torch generator moves as one process's with the
  // global batch would), and with `statistics` so are BatchNorm's. Null: this process alone.
  void use_global_batch(const std::shared_ptr<CrossProcess>& group, bool statistics = true);

  SkillEncoder encoder{nullptr};
  SkillDecoder decoder{nullptr};
  InverseSkillModel inverse{nullptr};  // null unless config.with_inverse
  SkillPrior state_prior{nullptr};     // null unless config.with_state_prior

 private:
  SkillModelConfig config_;
  std::shared_ptr<CrossProcess> group_;
};
TORCH_MODULE(SkillModel);

// Number of scalar parameters (buffers such as BatchNorm running stats excluded).
int64_t parameter_count(const torch::nn::Module& module);

}  // namespace fist
