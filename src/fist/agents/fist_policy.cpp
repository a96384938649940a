#include "fist/agents/fist_policy.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "fist/common/error.h"

namespace fist {
namespace {

constexpr int64_t kBlock = 64;  // pooled states scored together, their scores held in registers
typedef float Vec8 __attribute__((vector_size(32)));

// Scores s_p = ||e_p||^2 - 2 q . e_p (= ||q - e_p||^2 - ||q||^2, so the same order) over the pool
// stored block-major ([P/64][E][64], padded with +inf norms) and returns the best index. Each block's
// 64 scores stay in eight vector registers while the E dimensions stream past. Compiled for
// AVX2+FMA and for the baseline, picked at run time.
__attribute__((target_clones("arch=x86-64-v3", "default")))
int64_t nearest_in_blocks(const float* q, const float* blocks, const float* norms, int64_t block_count, int64_t dims) {
  float best = __builtin_inff();
  int64_t best_index = 0;
  for (int64_t b = 0; b < block_count; ++b) {
    const float* e = blocks + b * dims * kBlock;
    Vec8 acc[8];
    for (int j = 0; j < 8; ++j) std::memcpy(&acc[j], norms + b * kBlock + 8 * j, sizeof(Vec8));
    for (int64_t k = 0; k < dims; ++k, e += kBlock) {
      const Vec8 qk = Vec8{} + (-2.f * q[k]);
      for (int j = 0; j < 8; ++j) {
        Vec8 v;
        std::memcpy(&v, e + 8 * j, sizeof v);
        acc[j] += qk * v;
      }
    }
    float scores[kBlock];
    std::memcpy(scores, acc, sizeof scores);
    for (int64_t j = 0; j < kBlock; ++j)
      if (scores[j] < best) {
        best = scores[j];
        best_index = b * kBlock + j;
      }
  }
  return best_index;
}

}  // namespace

FistPolicy::FistPolicy(FistNetworks networks, const Dataset& demos, const std::vector<Episode>& demo_episodes,
                       const FistPolicyOptions& options)
    : nets_(std::move(networks)), options_(options), state_dim_(nets_.state_dim), action_dim_(nets_.action_dim),
      latent_dim_(nets_.latent_dim) {
  if (options_.horizon < 1) throw Error("FIST policy: horizon must be at least 1");
  if (options_.reselect_every < 1) throw Error("FIST policy: re-selection interval must be at least 1 step");
  if (options_.max_batch < 1) throw Error("FIST policy: max batch must be at least 1");
  if (demos.observation_dim() != state_dim_)
    throw Error("FIST policy: the demos have " + std::to_string(demos.observation_dim()) +
                "-dimensional observations but the networks expect " + std::to_string(state_dim_));
  if (nets_.decoder.input_dim() != state_dim_ + latent_dim_ || nets_.decoder.output_dim() != action_dim_ ||
      nets_.inverse.input_dim() != 2 * state_dim_ || nets_.inverse.output_dim() != 2 * latent_dim_)
    throw Error("FIST policy: decoder / inverse model shapes do not match the state, action and latent sizes");
  if (options_.distance == LookupDistance::Learned && nets_.distance_encoder.empty())
    throw Error("FIST policy: the learned distance was asked for but no distance encoder was given");

  // Pool every demo state; remember where each demo ends for the look-ahead.
  for (const auto& e : demo_episodes) {
    if (e.length() <= 0) continue;
    const int64_t first = static_cast<int64_t>(lookahead_.size());
    for (int64_t t = e.begin; t < e.end; ++t) {
      for (int64_t k = 0; k < state_dim_; ++k) pool_.push_back(static_cast<float>(demos.observations.at(t, k)));
      lookahead_.push_back(first + std::min(t - e.begin + options_.horizon, e.length() - 1));
    }
  }
  pool_size_ = static_cast<int64_t>(lookahead_.size());
  if (pool_size_ == 0) throw Error("FIST policy: the demonstrations hold no state");

  const int64_t B = options_.max_batch;
  if (options_.distance == LookupDistance::Learned) {
    embed_dim_ = nets_.distance_encoder.output_dim();
    pool_embedded_.resize(static_cast<size_t>(pool_size_ * embed_dim_));
    std::vector<float> scratch(static_cast<size_t>(nets_.distance_encoder.scratch_floats(pool_size_)));
    nets_.distance_encoder.forward(pool_.data(), pool_size_, pool_embedded_.data(), scratch.data());
  } else {
    embed_dim_ = state_dim_;
    pool_embedded_ = pool_;
  }
  // Block-major copy of the pooled look-up vectors for the scan; padding never wins (+inf norm).
  const int64_t blocks = (pool_size_ + kBlock - 1) / kBlock;
  pool_blocks_.assign(static_cast<size_t>(blocks * kBlock * embed_dim_), 0.f);
  pool_norms_.assign(static_cast<size_t>(blocks * kBlock), std::numeric_limits<float>::infinity());
  for (int64_t p = 0; p < pool_size_; ++p) {
    float norm = 0.f;
    for (int64_t k = 0; k < embed_dim_; ++k) {
      const float v = pool_embedded_[static_cast<size_t>(p * embed_dim_ + k)];
      pool_blocks_[static_cast<size_t>(((p / kBlock) * embed_dim_ + k) * kBlock + p % kBlock)] = v;
      norm += v * v;
    }
    pool_norms_[static_cast<size_t>(p)] = norm;
  }
  rngs_.resize(static_cast<size_t>(B));
  steps_since_select_.assign(static_cast<size_t>(B), 0);
  for (int64_t b = 0; b < B; ++b) reset(b, static_cast<uint64_t>(b));
  z_.assign(static_cast<size_t>(B * latent_dim_), 0.f);
  obs_f_.resize(static_cast<size_t>(B * state_dim_));
  embedded_.resize(static_cast<size_t>(B * embed_dim_));
  inverse_in_.resize(static_cast<size_t>(B * 2 * state_dim_));
  inverse_out_.resize(static_cast<size_t>(B * 2 * latent_dim_));
  decoder_in_.resize(static_cast<size_t>(B * (state_dim_ + latent_dim_)));
  decoder_out_.resize(static_cast<size_t>(B * action_dim_));
  const int64_t scratch = std::max({nets_.decoder.scratch_floats(B), nets_.inverse.scratch_floats(B),
                                    nets_.distance_encoder.scratch_floats(B)});
  scratch_.resize(static_cast<size_t>(scratch));
  selecting_.reserve(static_cast<size_t>(B));
}

void FistPolicy::reset(int64_t slot, uint64_t seed) {
  if (slot < 0 || slot >= options_.max_batch)
    throw Error("FIST policy: slot " + std::to_string(slot) + " outside the batch of " +
                std::to_string(options_.max_batch));
  rngs_[static_cast<size_t>(slot)].seed_with(seed);
  steps_since_select_[static_cast<size_t>(slot)] = options_.reselect_every;  // select at the next step
}


int64_t FistPolicy::nearest_in_pool(const float* q) {
  return nearest_in_blocks(q, pool_blocks_.data(), pool_norms_.data(), (pool_size_ + kBlock - 1) / kBlock,
                           embed_dim_);
}

int64_t FistPolicy::nearest_demo_state(const double* observation) {
  for (int64_t k = 0; k < state_dim_; ++k) obs_f_[static_cast<size_t>(k)] = static_cast<float>(observation[k]);
  if (options_.distance == LookupDistance::Euclidean) return nearest_in_pool(obs_f_.data());
  nets_.distance_encoder.forward(obs_f_.data(), 1, embedded_.data(), scratch_.data());
  return nearest_in_pool(embedded_.data());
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
    // Gather the due slots' states, embed them in one batched pass, then look up each target.
    for (int64_t i = 0; i < m; ++i) {
      const double* obs = observations + selecting_[static_cast<size_t>(i)] * state_dim_;
      for (int64_t k = 0; k < state_dim_; ++k) obs_f_[static_cast<size_t>(i * state_dim_ + k)] = static_cast<float>(obs[k]);
    }
    const float* queries = obs_f_.data();
    if (options_.distance == LookupDistance::Learned) {
      nets_.distance_encoder.forward(obs_f_.data(), m, embedded_.data(), scratch_.data());
      queries = embedded_.data();
    }
    for (int64_t i = 0; i < m; ++i) {
      const int64_t target = lookahead_index(nearest_in_pool(queries + i * embed_dim_));
      float* in = inverse_in_.data() + i * 2 * state_dim_;
      std::copy(obs_f_.data() + i * state_dim_, obs_f_.data() + (i + 1) * state_dim_, in);
      std::copy(demo_state(target), demo_state(target) + state_dim_, in + state_dim_);
    }
    sample_skills();
  }
  decode(n, observations, actions);
}

void FistPolicy::act_batch_with_targets(int64_t n, const double* observations, const double* targets,
                                        double* actions) {
  const int64_t m = due_slots(n);
  for (int64_t i = 0; i < m; ++i) {
    const int64_t b = selecting_[static_cast<size_t>(i)];
    float* in = inverse_in_.data() + i * 2 * state_dim_;
    for (int64_t k = 0; k < state_dim_; ++k) {
      in[k] = static_cast<float>(observations[b * state_dim_ + k]);
      in[state_dim_ + k] = static_cast<float>(targets[b * state_dim_ + k]);
    }
  }
  if (m > 0) sample_skills();
  decode(n, observations, actions);
}

void FistPolicy::sample_skills() {
  const int64_t m = static_cast<int64_t>(selecting_.size());
  nets_.inverse.forward(inverse_in_.data(), m, inverse_out_.data(), scratch_.data());
  for (int64_t i = 0; i < m; ++i) {
    const int64_t b = selecting_[static_cast<size_t>(i)];
    const float* out = inverse_out_.data() + i * 2 * latent_dim_;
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
    std::copy(z_.data() + b * latent_dim_, z_.data() + (b + 1) * latent_dim_, in + state_dim_);
    ++steps_since_select_[static_cast<size_t>(b)];
  }
  nets_.decoder.forward(decoder_in_.data(), n, decoder_out_.data(), scratch_.data());
  for (int64_t i = 0; i < n * action_dim_; ++i) actions[i] = decoder_out_[static_cast<size_t>(i)];
}

}  // namespace fist
