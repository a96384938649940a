#include "fist/models/action_policy.h"

#include <nlohmann/json.hpp>

#include "fist/common/error.h"

namespace fist {

void ActionPolicyConfig::validate() const {
  if (state_dim < 1 || action_dim < 1 || hidden_dim < 1 || blocks < 0)
    throw Error("action policy: state_dim, action_dim and hidden_dim must be >= 1 and blocks >= 0");
  if (!(log_sigma_min < log_sigma_max)) throw Error("action policy: log_sigma_min must be below log_sigma_max");
}

std::string to_json(const ActionPolicyConfig& c) {
  nlohmann::ordered_json j;
  j["state_dim"] = c.state_dim;
  j["action_dim"] = c.action_dim;
  j["goal_conditioned"] = c.goal_conditioned;
  j["hidden_dim"] = c.hidden_dim;
  j["blocks"] = c.blocks;
  j["leaky_slope"] = c.leaky_slope;
  j["log_sigma_min"] = c.log_sigma_min;
  j["log_sigma_max"] = c.log_sigma_max;
  return j.dump(2);
}

ActionPolicyConfig action_policy_config_from_json(const std::string& text, const std::string& source) {
  ActionPolicyConfig c;
  try {
    const auto j = nlohmann::json::parse(text);
    c.state_dim = j.at("state_dim").get<int64_t>();
    c.action_dim = j.at("action_dim").get<int64_t>();
    c.goal_conditioned = j.at("goal_conditioned").get<bool>();
    c.hidden_dim = j.at("hidden_dim").get<int64_t>();
    c.blocks = j.at("blocks").get<int64_t>();
    c.leaky_slope = j.at("leaky_slope").get<double>();
    c.log_sigma_min = j.at("log_sigma_min").get<double>();
    c.log_sigma_max = j.at("log_sigma_max").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": not a valid action policy config: " + e.what());
  }
  c.validate();
  return c;
}

ActionPolicyImpl::ActionPolicyImpl(const ActionPolicyConfig& config) : config_(config) {
  config.validate();
  BlockMlpConfig m;
  m.input_dim = config.input_dim();
  m.hidden_dim = config.hidden_dim;
  m.blocks = config.blocks;
  m.output_dim = 2 * config.action_dim;
  m.leaky_slope = config.leaky_slope;
  mlp = register_module("mlp", BlockMlp(m));
}

DiagonalGaussian ActionPolicyImpl::forward(const torch::Tensor& states, const torch::Tensor& goals) {
  if (states.dim() != 2 || states.size(1) != config_.state_dim)
    throw Error("action policy: expected states [N, " + std::to_string(config_.state_dim) + "]");
  if (config_.goal_conditioned != goals.defined() || (goals.defined() && goals.sizes() != states.sizes()))
    throw Error(config_.goal_conditioned ? "action policy: goal-conditioned, expected goals shaped like the states"
                                         : "action policy: not goal-conditioned, but goals were given");
  const auto in = config_.goal_conditioned ? torch::cat({states, goals}, 1) : states;
  return DiagonalGaussian::from_params(mlp->forward(in), config_.log_sigma_min, config_.log_sigma_max);
}

torch::Tensor ActionPolicyImpl::nll(const torch::Tensor& states, const torch::Tensor& goals,
                                    const torch::Tensor& actions) {
  return -forward(states, goals).log_prob(actions).mean();
}

}  // namespace fist
