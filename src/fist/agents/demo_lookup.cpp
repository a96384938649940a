#include "fist/agents/demo_lookup.h"

#include <algorithm>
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

DemoLookup::DemoLookup(const Dataset& demos, const std::vector<Episode>& demo_episodes, int64_t horizon,
                       LookupDistance distance, DenseNetwork encoder, int64_t max_batch)
    : state_dim_(demos.observation_dim()), horizon_(horizon), max_batch_(max_batch), distance_(distance),
      encoder_(std::move(encoder)) {
  if (horizon_ < 1) throw Error("demo look-up: horizon must be at least 1");
  if (max_batch_ < 1) throw Error("demo look-up: max batch must be at least 1");
  if (distance_ == LookupDistance::Learned) {
    if (encoder_.empty()) throw Error("demo look-up: the learned distance was asked for but no distance encoder was given");
    if (encoder_.input_dim() != state_dim_)
      throw Error("demo look-up: the distance encoder takes " + std::to_string(encoder_.input_dim()) +
                  "-dimensional states, the demos have " + std::to_string(state_dim_));
  }
  // Pool every demo state; remember where each demo ends for the look-ahead.
  for (const auto& e : demo_episodes) {
    if (e.length() <= 0) continue;
    const int64_t first = static_cast<int64_t>(lookahead_.size());
    for (int64_t t = e.begin; t < e.end; ++t) {
      for (int64_t k = 0; k < state_dim_; ++k) pool_.push_back(static_cast<float>(demos.observations.at(t, k)));
      lookahead_.push_back(first + std::min(t - e.begin + horizon_, e.length() - 1));
    }
  }
  pool_size_ = static_cast<int64_t>(lookahead_.size());
  if (pool_size_ == 0) throw Error("demo look-up: the demonstrations hold no state");

  std::vector<float> embedded;
  if (distance_ == LookupDistance::Learned) {
    embed_dim_ = encoder_.output_dim();
    embedded.resize(static_cast<size_t>(pool_size_ * embed_dim_));
    std::vector<float> scratch(static_cast<size_t>(encoder_.scratch_floats(pool_size_)));
    encoder_.forward(pool_.data(), pool_size_, embedded.data(), scratch.data());
  } else {
    embed_dim_ = state_dim_;
    embedded = pool_;
  }
  // Block-major copy of the pooled look-up vectors for the scan; padding never wins (+inf norm).
  const int64_t blocks = (pool_size_ + kBlock - 1) / kBlock;
  pool_blocks_.assign(static_cast<size_t>(blocks * kBlock * embed_dim_), 0.f);
  pool_norms_.assign(static_cast<size_t>(blocks * kBlock), std::numeric_limits<float>::infinity());
  for (int64_t p = 0; p < pool_size_; ++p) {
    float norm = 0.f;
    for (int64_t k = 0; k < embed_dim_; ++k) {
      const float v = embedded[static_cast<size_t>(p * embed_dim_ + k)];
      pool_blocks_[static_cast<size_t>(((p / kBlock) * embed_dim_ + k) * kBlock + p % kBlock)] = v;
      norm += v * v;
    }
    pool_norms_[static_cast<size_t>(p)] = norm;
  }
  query_.resize(static_cast<size_t>(state_dim_));
  embedded_.resize(static_cast<size_t>(max_batch_ * embed_dim_));
  scratch_.resize(static_cast<size_t>(encoder_.empty() ? 0 : encoder_.scratch_floats(max_batch_)));
}

int64_t DemoLookup::nearest_embedded(const float* query) const {
  return nearest_in_blocks(query, pool_blocks_.data(), pool_norms_.data(), (pool_size_ + kBlock - 1) / kBlock,
                           embed_dim_);
}

void DemoLookup::nearest(int64_t n, const float* states, int64_t* indices) {
  if (n < 1 || n > max_batch_)
    throw Error("demo look-up: batch of " + std::to_string(n) + " outside 1.." + std::to_string(max_batch_));
  const float* queries = states;
  if (distance_ == LookupDistance::Learned) {
    encoder_.forward(states, n, embedded_.data(), scratch_.data());
    queries = embedded_.data();
  }
  for (int64_t i = 0; i < n; ++i) indices[i] = nearest_embedded(queries + i * embed_dim_);
}

int64_t DemoLookup::nearest(const double* state) {
  for (int64_t k = 0; k < state_dim_; ++k) query_[static_cast<size_t>(k)] = static_cast<float>(state[k]);
  int64_t index = 0;
  nearest(1, query_.data(), &index);
  return index;
}

}  // namespace fist
