#include "fist/agents/action_agent.h"

#include <algorithm>
#include <cmath>

#include "fist/common/error.h"

namespace fist {

ActionAgent::ActionAgent(DenseNetwork policy, int64_t state_dim, int64_t action_dim, std::unique_ptr<DemoLookup> lookup,
                         int64_t max_batch, ActionAgentOptions options)
    : policy_(std::move(policy)), state_dim_(state_dim), action_dim_(action_dim), max_batch_(max_batch),
      lookup_(std::move(lookup)), options_(options) {
  if (max_batch_ < 1) throw Error("action agent: max batch must be at least 1");
  const int64_t inputs = lookup_ ? 2 * state_dim_ : state_dim_;
  if (policy_.input_dim() != inputs || policy_.output_dim() != 2 * action_dim_)
    throw Error("action agent: the policy network maps " + std::to_string(policy_.input_dim()) + " -> " +
                std::to_string(policy_.output_dim()) + " values, expected " + std::to_string(inputs) + " -> " +
                std::to_string(2 * action_dim_) + (lookup_ ? " (goal-conditioned)" : ""));
  if (lookup_ && lookup_->state_dim() != state_dim_) throw Error("action agent: the look-up's states differ in size");
  obs_f_.resize(static_cast<size_t>(max_batch_ * state_dim_));
  in_.resize(static_cast<size_t>(max_batch_ * inputs));
  out_.resize(static_cast<size_t>(max_batch_ * 2 * action_dim_));
  scratch_.resize(static_cast<size_t>(policy_.scratch_floats(max_batch_)));
  nearest_.resize(static_cast<size_t>(max_batch_));
  rngs_.resize(static_cast<size_t>(max_batch_));
}

void ActionAgent::reset(int64_t slot, uint64_t seed) {
  if (slot < 0 || slot >= max_batch_)
    throw Error("action agent: slot " + std::to_string(slot) + " outside the batch of " + std::to_string(max_batch_));
  rngs_[static_cast<size_t>(slot)].seed_with(seed);
}

void ActionAgent::act_batch(int64_t n, const double* observations, double* actions) {
  if (n < 1 || n > max_batch_)
    throw Error("action agent: batch of " + std::to_string(n) + " outside 1.." + std::to_string(max_batch_));
  for (int64_t i = 0; i < n * state_dim_; ++i) obs_f_[static_cast<size_t>(i)] = static_cast<float>(observations[i]);
  if (lookup_) {
    lookup_->nearest(n, obs_f_.data(), nearest_.data());
    for (int64_t i = 0; i < n; ++i) {
      float* in = in_.data() + i * 2 * state_dim_;
      const float* target = lookup_->state(lookup_->lookahead_index(nearest_[static_cast<size_t>(i)]));
      std::copy(obs_f_.data() + i * state_dim_, obs_f_.data() + (i + 1) * state_dim_, in);
      std::copy(target, target + state_dim_, in + state_dim_);
    }
    policy_.forward(in_.data(), n, out_.data(), scratch_.data());
  } else {
    policy_.forward(obs_f_.data(), n, out_.data(), scratch_.data());
  }
  for (int64_t i = 0; i < n; ++i) {
    const float* mu = out_.data() + i * 2 * action_dim_;
    const float* log_sigma = mu + action_dim_;
    for (int64_t k = 0; k < action_dim_; ++k) {
      double a = mu[k];
      if (options_.sample) {
        const float ls = std::clamp(log_sigma[k], options_.log_sigma_min, options_.log_sigma_max);
        a += std::exp(static_cast<double>(ls)) * rngs_[static_cast<size_t>(i)].normal();
      }
      actions[i * action_dim_ + k] = a;
    }
  }
}

}  // namespace fist
