#include "fist/models/skill_model.h"

#include "fist/common/error.h"
#include "fist/models/init.h"

namespace fist {
namespace {

std::string shape_of(const torch::Tensor& t) {
  if (!t.defined()) return "undefined";
  std::string s = "[";
  for (int64_t d = 0; d < t.dim(); ++d) s += (d ? ", " : "") + std::to_string(t.size(d));
  return s + "]";
}

void require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

void require_positive(int64_t value, const char* name) {
  require(value >= 1, std::string("SkillModelConfig: ") + name + " must be >= 1, got " + std::to_string(value));
}

void require_shape(const torch::Tensor& t, int64_t dims, int64_t last, const char* what) {
  require(t.defined() && t.dim() == dims && t.size(-1) == last,
          std::string(what) + ": expected " + std::to_string(dims) + " dims with last dim " +
              std::to_string(last) + ", got " + shape_of(t));
}

BlockMlpConfig mlp_config(int64_t input, int64_t hidden, int64_t blocks, int64_t output, double slope) {
  BlockMlpConfig c;
  c.input_dim = input;
  c.hidden_dim = hidden;
  c.blocks = blocks;
  c.output_dim = output;
  c.leaky_slope = slope;
  return c;
}

}  // namespace

const char* prior_loss_name(PriorLoss kind) {
  return kind == PriorLoss::DetachedNll ? "detached_nll" : "analytic_kl";
}

PriorLoss prior_loss_from_string(const std::string& name) {
  if (name == "detached_nll") return PriorLoss::DetachedNll;
  if (name == "analytic_kl") return PriorLoss::AnalyticKl;
  throw Error("prior loss '" + name + "' is not one of: detached_nll, analytic_kl");
}

const char* latent_reduction_name(LatentReduction kind) { return kind == LatentReduction::Sum ? "sum" : "mean"; }

LatentReduction latent_reduction_from_string(const std::string& name) {
  if (name == "sum") return LatentReduction::Sum;
  if (name == "mean") return LatentReduction::Mean;
  throw Error("latent reduction '" + name + "' is not one of: sum, mean");
}

SkillModelConfig SkillModelConfig::maze(int64_t state_dim, int64_t action_dim) {
  SkillModelConfig c;
  c.state_dim = state_dim;
  c.action_dim = action_dim;
  return c;
}

SkillModelConfig SkillModelConfig::kitchen(int64_t state_dim, int64_t action_dim) {
  SkillModelConfig c = maze(state_dim, action_dim);
  c.encoder_embed = 128;
  c.decoder_blocks = 5;
  c.beta = 5e-4;
  return c;
}

void SkillModelConfig::validate() const {
  require_positive(state_dim, "state_dim");
  require_positive(action_dim, "action_dim");
  require_positive(latent_dim, "latent_dim");
  require_positive(encoder_step_width, "encoder_step_width");
  require_positive(encoder_hidden, "encoder_hidden");
  require_positive(encoder_embed, "encoder_embed");
  require_positive(decoder_hidden, "decoder_hidden");
  require_positive(inverse_hidden, "inverse_hidden");
  require_positive(prior_hidden, "prior_hidden");
  require(decoder_blocks >= 0 && inverse_blocks >= 0 && prior_blocks >= 0,
          "SkillModelConfig: block counts must be >= 0");
  require(beta >= 0.0, "SkillModelConfig: beta must be >= 0, got " + std::to_string(beta));
  require(hidden_state_dims >= 0 && hidden_state_dims < state_dim,
          "SkillModelConfig: hidden_state_dims must be in 0.." + std::to_string(state_dim - 1) + " (below the state's size), got " +
              std::to_string(hidden_state_dims));
  require(inverse_goal_dims >= 0 && inverse_goal_dims <= state_dim,
          "SkillModelConfig: inverse_goal_dims must be in 0.." + std::to_string(state_dim) + " (the state's size), got " +
              std::to_string(inverse_goal_dims));
  require(log_sigma_min < log_sigma_max, "SkillModelConfig: log_sigma_min must be below log_sigma_max");
  require(leaky_slope >= 0.0, "SkillModelConfig: leaky_slope must be >= 0");
}

// The states [..., S] with their first `dims` coordinates set to 0 (hidden_state_dims).
static torch::Tensor hide_leading(const torch::Tensor& states, int64_t dims) {
  if (dims == 0) return states;
  const int64_t last = states.dim() - 1;
  return torch::cat({torch::zeros_like(states.narrow(last, 0, dims)), states.narrow(last, dims, states.size(last) - dims)},
                    last);
}

// ---- encoder ----

SkillEncoderImpl::SkillEncoderImpl(const SkillModelConfig& config) : config_(config) {
  config.validate();
  step_embed = register_module(
      "step_embed", torch::nn::Linear(config.state_dim + config.action_dim, config.encoder_step_width));
  lstm = register_module("lstm", torch::nn::LSTM(torch::nn::LSTMOptions(config.encoder_step_width,
                                                                         config.encoder_hidden)
                                                      .num_layers(1)
                                                      .batch_first(true)));
  output = register_module("output", torch::nn::Linear(config.encoder_hidden, config.encoder_embed));
  head = register_module("head", torch::nn::Linear(config.encoder_embed, 2 * config.latent_dim));
  init_linear(step_embed);
  init_lstm(lstm, config.lstm_forget_bias);
  init_linear(output);
  init_linear(head);
}

DiagonalGaussian SkillEncoderImpl::forward(const torch::Tensor& states, const torch::Tensor& actions) {
  require_shape(actions, 3, config_.action_dim, "SkillEncoder actions [B, H, A]");
  require_shape(states, 3, config_.state_dim, "SkillEncoder states [B, T, S]");
  const int64_t batch = actions.size(0), horizon = actions.size(1);
  require(states.size(0) == batch && states.size(1) >= horizon && horizon >= 1,
          "SkillEncoder: states " + shape_of(states) + " do not cover actions " + shape_of(actions));
  const auto inputs = torch::cat({actions, hide_leading(states.narrow(1, 0, horizon), config_.hidden_state_dims)},
                                 2);  // per step cat(a_k, s_k)

  // step_embed followed by the LSTM's input weights is one affine map, so compose the small weight
  // matrices ([4h, W] x [W, S+A]) instead of materialising the [B*H, W] embedding: the same function
  // and (up to rounding) the same gradients for every parameter, at a fraction of the FLOPs.
  const auto weights = lstm->all_weights();  // weight_ih, weight_hh, bias_ih, bias_hh
  const auto& w_ih = weights[0];
  const auto fused_w_ih = w_ih.mm(step_embed->weight);
  const auto fused_b_ih = torch::addmv(weights[2], w_ih, step_embed->bias);
  const auto zeros = torch::zeros({1, batch, config_.encoder_hidden}, inputs.options());
  const auto result = torch::lstm(inputs, {zeros, zeros}, {fused_w_ih, weights[1], fused_b_ih, weights[3]},
                                  /*has_biases=*/true, /*num_layers=*/1, /*dropout=*/0.0, is_training(),
                                  /*bidirectional=*/false, /*batch_first=*/true);
  const auto last_output = std::get<1>(result).squeeze(0);  // h at the last step: [B, hidden]
  const auto params = head->forward(output->forward(last_output));
  return DiagonalGaussian::from_params(params, config_.log_sigma_min, config_.log_sigma_max);
}

// ---- decoder ----

SkillDecoderImpl::SkillDecoderImpl(const SkillModelConfig& config) : hidden_dims_(config.hidden_state_dims) {
  config.validate();
  mlp = register_module("mlp", BlockMlp(mlp_config(config.state_dim + config.latent_dim, config.decoder_hidden,
                                                   config.decoder_blocks, config.action_dim,
                                                   config.leaky_slope)));
}

torch::Tensor SkillDecoderImpl::forward(const torch::Tensor& states, const torch::Tensor& z) {
  require(states.dim() == 2 && z.dim() == 2 && states.size(0) == z.size(0),
          "SkillDecoder: expected states [N, S] and z [N, Z], got " + shape_of(states) + " and " + shape_of(z));
  return mlp->forward(torch::cat({hide_leading(states, hidden_dims_), z}, 1));
}

torch::Tensor SkillDecoderImpl::decode_window(const torch::Tensor& states, const torch::Tensor& z) {
  require(states.dim() == 3 && z.dim() == 2 && states.size(0) == z.size(0),
          "SkillDecoder: expected states [B, T, S] and z [B, Z], got " + shape_of(states) + " and " +
              shape_of(z));
  const int64_t batch = states.size(0), steps = states.size(1);
  const auto inputs =
      torch::cat({hide_leading(states, hidden_dims_), z.unsqueeze(1).expand({batch, steps, z.size(1)})}, 2);
  const auto actions = mlp->forward(inputs.view({batch * steps, inputs.size(2)}));
  return actions.view({batch, steps, actions.size(1)});
}

// ---- inverse skill model and skill prior ----

InverseSkillModelImpl::InverseSkillModelImpl(const SkillModelConfig& config)
    : log_sigma_min_(config.log_sigma_min), log_sigma_max_(config.log_sigma_max),
      goal_dims_(config.inverse_goal_size()), relative_(config.inverse_goal_relative),
      hidden_dims_(config.hidden_state_dims) {
  config.validate();
  mlp = register_module("mlp", BlockMlp(mlp_config(config.state_dim + goal_dims_, config.inverse_hidden,
                                                   config.inverse_blocks, 2 * config.latent_dim,
                                                   config.leaky_slope)));
}

DiagonalGaussian InverseSkillModelImpl::forward(const torch::Tensor& start, const torch::Tensor& goal) {
  require(start.dim() == 2 && goal.sizes() == start.sizes(),
          "InverseSkillModel: expected start and goal [N, S], got " + shape_of(start) + " and " + shape_of(goal));
  torch::Tensor target = goal.narrow(1, 0, goal_dims_);
  if (relative_) target = target - start.narrow(1, 0, goal_dims_);
  return DiagonalGaussian::from_params(mlp->forward(torch::cat({hide_leading(start, hidden_dims_), target}, 1)),
                                       log_sigma_min_, log_sigma_max_);
}

SkillPriorImpl::SkillPriorImpl(const SkillModelConfig& config)
    : log_sigma_min_(config.log_sigma_min), log_sigma_max_(config.log_sigma_max),
      hidden_dims_(config.hidden_state_dims) {
  config.validate();
  mlp = register_module("mlp", BlockMlp(mlp_config(config.state_dim, config.prior_hidden, config.prior_blocks,
                                                   2 * config.latent_dim, config.leaky_slope)));
}

DiagonalGaussian SkillPriorImpl::forward(const torch::Tensor& state) {
  require(state.dim() == 2, "SkillPrior: expected state [N, S], got " + shape_of(state));
  return DiagonalGaussian::from_params(mlp->forward(hide_leading(state, hidden_dims_)), log_sigma_min_, log_sigma_max_);
}

// ---- the bundle ----

std::vector<std::pair<std::string, double>> SkillLosses::values() const {
  std::vector<std::pair<std::string, double>> out;
  auto add = [&](const char* name, const torch::Tensor& t) {
    if (t.defined()) out.emplace_back(name, t.item<double>());
  };
  add("total", total);
  add("rec", rec);
  add("kl", kl);
  add("inverse_prior", inverse_prior);
  add("state_prior", state_prior);
  return out;
}

SkillModelImpl::SkillModelImpl(const SkillModelConfig& config) : config_(config) {
  config.validate();
  encoder = register_module("encoder", SkillEncoder(config));
  decoder = register_module("decoder", SkillDecoder(config));
  if (config.with_inverse) inverse = register_module("inverse", InverseSkillModel(config));
  if (config.with_state_prior) state_prior = register_module("state_prior", SkillPrior(config));
}

SkillForward SkillModelImpl::forward(const SkillBatch& batch) {
  require_shape(batch.states, 3, config_.state_dim, "SkillBatch states [B, H+1, S]");
  require_shape(batch.actions, 3, config_.action_dim, "SkillBatch actions [B, H, A]");
  const int64_t horizon = batch.horizon();
  require(horizon >= 1 && batch.states.size(1) == horizon + 1 && batch.states.size(0) == batch.actions.size(0),
          "SkillBatch: states " + shape_of(batch.states) + " must be [B, H+1, S] for actions " +
              shape_of(batch.actions));
  SkillForward out;
  out.posterior = encoder->forward(batch.states, batch.actions);
  if (group_) {
    const int64_t rows = out.posterior.mu.size(0), rank = group_->rank();
    const auto noise = torch::randn({rows * group_->world_size(), out.posterior.mu.size(1)}, out.posterior.mu.options());
    out.z = out.posterior.rsample(noise.slice(0, rank * rows, (rank + 1) * rows));
  } else {
    out.z = out.posterior.rsample();
  }
  out.reconstruction = decoder->decode_window(batch.states.narrow(1, 0, horizon), out.z);
  const auto first = batch.states.select(1, 0);
  if (inverse) out.inverse = inverse->forward(first, batch.states.select(1, horizon));
  if (state_prior) out.state_prior = state_prior->forward(first);
  return out;
}

void SkillModelImpl::use_global_batch(const std::shared_ptr<CrossProcess>& group, bool statistics) {
  group_ = group;
  use_global_batch_statistics(*this, statistics ? group : nullptr);
}

SkillLosses SkillModelImpl::loss(const SkillBatch& batch) { return loss(batch, forward(batch)); }

SkillLosses SkillModelImpl::loss(const SkillBatch& batch, const SkillForward& out) const {
  SkillLosses l;
  l.rec = 0.5 * torch::mse_loss(out.reconstruction, batch.actions);
  // Per sample, the densities sum over the Z dimensions; the authors' form averages over them.
  auto batch_mean = [&](const torch::Tensor& per_sample) {
    const torch::Tensor m = per_sample.mean();
    return config_.latent_reduction == LatentReduction::Mean ? m / static_cast<double>(config_.latent_dim) : m;
  };
  l.kl = batch_mean(out.posterior.kl_to_standard_normal());
  auto prior_term = [&](const DiagonalGaussian& prior) {
    if (config_.prior_loss == PriorLoss::DetachedNll) return batch_mean(-prior.log_prob(out.z.detach()));
    return batch_mean(out.posterior.detach().kl_to(prior));
  };
  l.total = l.rec + config_.beta * l.kl;
  if (out.inverse.mu.defined()) {
    l.inverse_prior = prior_term(out.inverse);
    l.total = l.total + l.inverse_prior;
  }
  if (out.state_prior.mu.defined()) {
    l.state_prior = prior_term(out.state_prior);
    l.total = l.total + l.state_prior;
  }
  return l;
}

int64_t parameter_count(const torch::nn::Module& module) {
  int64_t total = 0;
  for (const auto& p : module.parameters()) total += p.numel();
  return total;
}

}  // namespace fist
