#include "fist/runtime/fist_policy.h"

#include <algorithm>
#include <cmath>

#include "fist/common/error.h"

namespace fist {

const char* lookup_distance_name(LookupDistance distance) {
  return distance == LookupDistance::Learned ? "learned" : "euclidean";
}

LookupDistance lookup_distance_named(const std::string& name) {
  if (name == "learned") return LookupDistance::Learned;
  if (name == "euclidean") return LookupDistance::Euclidean;
  throw Error("must be learned or euclidean, got '" + name + "'");
}

const char* skill_source_name(SkillSource source) {
  switch (source) {
    case SkillSource::InverseLookahead: return "inverse";
    case SkillSource::StatePrior: return "prior";
    case SkillSource::StatePriorClosest: return "prior-closest";
    case SkillSource::StatePriorLookahead: return "prior-h-ahead";
  }
  return "?";
}

SkillSource skill_source_named(const std::string& name) {
  for (const auto s : {SkillSource::InverseLookahead, SkillSource::StatePrior, SkillSource::StatePriorClosest,
                       SkillSource::StatePriorLookahead})
    if (name == skill_source_name(s)) return s;
  throw Error("must be inverse, prior, prior-closest or prior-h-ahead, got '" + name + "'");
}


FistPolicy::FistPolicy(FistNetworks networks, const DemoStates& demos, const FistPolicyOptions& options)
    : nets_(std::move(networks)), options_(options), state_dim_(nets_.state_dim), action_dim_(nets_.action_dim),
      latent_dim_(nets_.latent_dim), goal_dim_(nets_.goal_dim > 0 ? nets_.goal_dim : nets_.state_dim) {
  if (options_.reselect_every < 1) throw Error("FIST policy: re-selection interval must be at least 1 step");
  if (options_.horizon <= 0) {
    if (nets_.horizon <= 0)
      throw Error("FIST policy: give the look-ahead horizon H (the networks do not record the one they were trained on)");
    options_.horizon = nets_.horizon;
  } else if (nets_.horizon > 0 && options_.horizon != nets_.horizon) {
    throw Error("FIST policy: a look-ahead of H = " + std::to_string(options_.horizon) +
                " steps, but the skills were trained on windows of H = " + std::to_string(nets_.horizon) +
                " (the inverse model maps a state and the one H steps later to a skill)");
  }
  if (options_.half_precision_weights)
    for (DenseNetwork* net : {&nets_.decoder, &nets_.inverse, &nets_.state_prior, &nets_.distance_encoder})
      if (!net->empty()) net->use_half_precision_weights();
  if (options_.max_batch < 1) throw Error("FIST policy: max batch must be at least 1");
  const bool uses_inverse = options_.source == SkillSource::InverseLookahead;
  const DenseNetwork& skill_net = uses_inverse ? nets_.inverse : nets_.state_prior;
  if (goal_dim_ > state_dim_)
    throw Error("FIST policy: the inverse model reads " + std::to_string(goal_dim_) + " target coordinates of a " +
                std::to_string(state_dim_) + "-dimensional state");
  const int64_t skill_inputs = uses_inverse ? state_dim_ + goal_dim_ : state_dim_;
  if (skill_net.empty())
    throw Error(uses_inverse ? "FIST policy: the skill model has no inverse skill model q(z | s, s')"
                             : "FIST policy: the skill model has no state prior p(z | s) (train it with the SPiRL prior)");
  if (nets_.decoder.input_dim() != state_dim_ + latent_dim_ || nets_.decoder.output_dim() != action_dim_ ||
      skill_net.input_dim() != skill_inputs || skill_net.output_dim() != 2 * latent_dim_)
    throw Error("FIST policy: decoder / skill network shapes do not match the state, action and latent sizes");
  if (options_.source != SkillSource::StatePrior) {
    if (demos.state_dim != state_dim_)
      throw Error("FIST policy: the demos have " + std::to_string(demos.state_dim) +
                  "-dimensional observations but the networks expect " + std::to_string(state_dim_));
    lookup_ = std::make_unique<DemoLookup>(demos, options_.horizon, options_.distance,
                                           options_.distance == LookupDistance::Learned ? nets_.distance_encoder
                                                                                        : DenseNetwork{},
                                           options_.max_batch, options_.lookup_dims);
  } else if (options_.horizon < 1) {
    throw Error("demo look-up: horizon must be at least 1");
  }

  const int64_t B = options_.max_batch;
  rngs_.resize(static_cast<size_t>(B));
  steps_since_select_.assign(static_cast<size_t>(B), 0);
  for (int64_t b = 0; b < B; ++b) reset(b, static_cast<uint64_t>(b));
  z_.assign(static_cast<size_t>(B * latent_dim_), 0.f);
  obs_f_.resize(static_cast<size_t>(B * state_dim_));
  skill_in_.resize(static_cast<size_t>(B * (state_dim_ + goal_dim_)));
  skill_out_.resize(static_cast<size_t>(B * 2 * latent_dim_));
  decoder_in_.resize(static_cast<size_t>(B * (state_dim_ + latent_dim_)));
  decoder_out_.resize(static_cast<size_t>(B * action_dim_));
  scratch_.resize(static_cast<size_t>(std::max(nets_.decoder.scratch_floats(B), skill_net.scratch_floats(B))));
  selecting_.reserve(static_cast<size_t>(B));
  nearest_.resize(static_cast<size_t>(B));
}

void FistPolicy::reset(int64_t slot, uint64_t seed) {
  if (slot < 0 || slot >= options_.max_batch)
    throw Error("FIST policy: slot " + std::to_string(slot) + " outside the batch of " +
                std::to_string(options_.max_batch));
  rngs_[static_cast<size_t>(slot)].seed_with(seed);
  steps_since_select_[static_cast<size_t>(slot)] = options_.reselect_every;  // select at the next step
}

int64_t FistPolicy::due_slots(int64_t n) {
  if (n < 1 || n > options_.max_batch)
    throw Error("FIST policy: batch of " + std::to_string(n) + " outside 1.." + std::to_string(options_.max_batch));
  selecting_.clear();
  for (int64_t b = 0; b < n; ++b)
    if (steps_since_select_[static_cast<size_t>(b)] >= options_.reselect_every) selecting_.push_back(b);
  return static_cast<int64_t>(selecting_.size());
}

void FistPolicy::act_batch(int64_t n, const double* observations, double* actions) {
  const int64_t m = due_slots(n);
  if (m > 0) {
    // Gather the due slots' states, look each one up in one batched pass, then build the skill
    // network's input: (s_t, target) for FIST, the conditioning state for SPiRL.
    for (int64_t i = 0; i < m; ++i) {
      const double* obs = observations + selecting_[static_cast<size_t>(i)] * state_dim_;
      for (int64_t k = 0; k < state_dim_; ++k) obs_f_[static_cast<size_t>(i * state_dim_ + k)] = static_cast<float>(obs[k]);
    }
    if (lookup_) lookup_->nearest(m, obs_f_.data(), nearest_.data());
    for (int64_t i = 0; i < m; ++i) {
      const float* s = obs_f_.data() + i * state_dim_;
      switch (options_.source) {
        case SkillSource::InverseLookahead: {
          const float* target = lookup_->state(lookup_->lookahead_index(nearest_[static_cast<size_t>(i)]));
          float* in = skill_in_.data() + i * (state_dim_ + goal_dim_);
          std::copy(s, s + state_dim_, in);
          std::copy(target, target + goal_dim_, in + state_dim_);
          if (nets_.goal_relative)
            for (int64_t k = 0; k < goal_dim_; ++k) in[state_dim_ + k] -= s[k];
          break;
        }
        case SkillSource::StatePrior:
          std::copy(s, s + state_dim_, skill_in_.data() + i * state_dim_);
          break;
        case SkillSource::StatePriorClosest:
        case SkillSource::StatePriorLookahead: {
          int64_t index = nearest_[static_cast<size_t>(i)];
          if (options_.source == SkillSource::StatePriorLookahead) index = lookup_->lookahead_index(index);
          std::copy(lookup_->state(index), lookup_->state(index) + state_dim_, skill_in_.data() + i * state_dim_);
          break;
        }
      }
    }
    // Every row starts with the state the networks read: its hidden coordinates read as 0.
    const int64_t row = options_.source == SkillSource::InverseLookahead ? state_dim_ + goal_dim_ : state_dim_;
    for (int64_t i = 0; i < m; ++i) std::fill_n(skill_in_.data() + i * row, nets_.hidden_state_dims, 0.f);
    sample_skills(options_.source == SkillSource::InverseLookahead ? nets_.inverse : nets_.state_prior);
  }
  decode(n, observations, actions);
}

void FistPolicy::act_batch_with_targets(int64_t n, const double* observations, const double* targets,
                                        double* actions) {
  if (nets_.inverse.empty()) throw Error("FIST policy: targets need the inverse skill model");
  const int64_t m = due_slots(n);
  for (int64_t i = 0; i < m; ++i) {
    const int64_t b = selecting_[static_cast<size_t>(i)];
    float* in = skill_in_.data() + i * (state_dim_ + goal_dim_);
    for (int64_t k = 0; k < state_dim_; ++k) in[k] = static_cast<float>(observations[b * state_dim_ + k]);
    for (int64_t k = 0; k < goal_dim_; ++k) in[state_dim_ + k] = static_cast<float>(targets[b * state_dim_ + k]);
    if (nets_.goal_relative)
      for (int64_t k = 0; k < goal_dim_; ++k) in[state_dim_ + k] -= in[k];
    std::fill(in, in + nets_.hidden_state_dims, 0.f);
  }
  if (m > 0) sample_skills(nets_.inverse);
  decode(n, observations, actions);
}

void FistPolicy::sample_skills(const DenseNetwork& network) {
  const int64_t m = static_cast<int64_t>(selecting_.size());
  network.forward(skill_in_.data(), m, skill_out_.data(), scratch_.data());
  for (int64_t i = 0; i < m; ++i) {
    const int64_t b = selecting_[static_cast<size_t>(i)];
    const float* out = skill_out_.data() + i * 2 * latent_dim_;
    float* z = z_.data() + b * latent_dim_;
    Rng& rng = rngs_[static_cast<size_t>(b)];
    for (int64_t k = 0; k < latent_dim_; ++k) {
      const float mu = out[k];
      if (options_.sample_z) {
        const float log_sigma = std::clamp(out[latent_dim_ + k], nets_.log_sigma_min, nets_.log_sigma_max);
        z[k] = mu + std::exp(log_sigma) * static_cast<float>(rng.normal());
      } else {
        z[k] = mu;
      }
    }
    steps_since_select_[static_cast<size_t>(b)] = 0;
  }
}

void FistPolicy::decode(int64_t n, const double* observations, double* actions) {
  const int64_t width = state_dim_ + latent_dim_;
  for (int64_t b = 0; b < n; ++b) {
    float* in = decoder_in_.data() + b * width;
    for (int64_t k = 0; k < state_dim_; ++k) in[k] = static_cast<float>(observations[b * state_dim_ + k]);
    std::fill(in, in + nets_.hidden_state_dims, 0.f);
    std::copy(z_.data() + b * latent_dim_, z_.data() + (b + 1) * latent_dim_, in + state_dim_);
    ++steps_since_select_[static_cast<size_t>(b)];
  }
  nets_.decoder.forward(decoder_in_.data(), n, decoder_out_.data(), scratch_.data());
  for (int64_t i = 0; i < n * action_dim_; ++i) actions[i] = decoder_out_[static_cast<size_t>(i)];
}

}  // namespace fist
