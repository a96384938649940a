#include "fist/runtime/nearest_states.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "fist/common/error.h"

namespace fist {
namespace {

constexpr int64_t kBlock = 64;  // pooled states scored together, their scores held in registers
typedef float Vec8 __attribute__((vector_size(32)));

// Scores s_p = ||e_p||^2 - 2 q . e_p (= ||q - e_p||^2 - ||q||^2, so the same order) of one block
// of 64 pooled states ([E][64], block-major) into `acc`: the 64 scores stay in eight vector
// registers while the E dimensions stream past. Inlined into the callers' AVX2+FMA and baseline
// versions, picked at run time.
__attribute__((always_inline)) inline void score_block(const float* q, const float* e, const float* norms, int64_t dims,
                                                       Vec8* acc) {
  for (int j = 0; j < 8; ++j) std::memcpy(&acc[j], norms + 8 * j, sizeof(Vec8));
  for (int64_t k = 0; k < dims; ++k, e += kBlock) {
    const Vec8 qk = Vec8{} + (-2.f * q[k]);
    for (int j = 0; j < 8; ++j) {
      Vec8 v;
      std::memcpy(&v, e + 8 * j, sizeof v);
      acc[j] += qk * v;
    }
  }
}

// One block's 64 scores, written out.
__attribute__((target_clones("arch=x86-64-v3", "default")))
void block_scores(const float* q, const float* e, const float* norms, int64_t dims, float* scores) {
  Vec8 acc[8];
  score_block(q, e, norms, dims, acc);
  std::memcpy(scores, acc, sizeof(float) * kBlock);
}

typedef int32_t Vec8i __attribute__((vector_size(32)));

// The first pooled index with the smallest score over `blocks` blocks, and that score: the same
// scores as block_scores, with the running minimum and the block it came from kept per lane in
// registers instead of a pass over every score.
__attribute__((target_clones("arch=x86-64-v3", "default")))
int64_t argmin_scores(const float* q, const float* e, const float* norms, int64_t blocks, int64_t dims,
                      float* best_score) {
  constexpr float inf = std::numeric_limits<float>::infinity();
  Vec8 best[8];
  Vec8i best_block[8];
  for (int j = 0; j < 8; ++j) {
    best[j] = Vec8{} + inf;
    best_block[j] = Vec8i{};
  }
  for (int64_t b = 0; b < blocks; ++b, norms += kBlock, e += dims * kBlock) {
    Vec8 acc[8];
    score_block(q, e, norms, dims, acc);
    const Vec8i block = Vec8i{} + static_cast<int32_t>(b);
    for (int j = 0; j < 8; ++j) {
      const Vec8i better = acc[j] < best[j];  // strict: a lane keeps the first block of its minimum
      best[j] = better ? acc[j] : best[j];
      best_block[j] = better ? block : best_block[j];
    }
  }
  // The smallest over the 64 lanes, the lowest pooled index among equal ones: what a scan in
  // index order with a strict comparison finds.
  float value = inf;
  int64_t index = 0;
  for (int j = 0; j < 8; ++j)
    for (int l = 0; l < 8; ++l) {
      const float v = best[j][l];
      const int64_t i = static_cast<int64_t>(best_block[j][l]) * kBlock + 8 * j + l;
      if (v < value || (v == value && v != inf && i < index)) {
        value = v;
        index = i;
      }
    }
  *best_score = value;
  return index;
}

float squared_norm(const float* v, int64_t n) {
  float s = 0.f;
  for (int64_t k = 0; k < n; ++k) s += v[k] * v[k];
  return s;
}

}  // namespace

NearestStates::NearestStates(std::vector<float> states, int64_t state_dim, LookupDistance distance,
                             DenseNetwork encoder, int64_t max_batch, const std::string& who, int64_t euclidean_dims)
    : state_dim_(state_dim), max_batch_(max_batch), distance_(distance), encoder_(std::move(encoder)),
      states_(std::move(states)) {
  if (max_batch_ < 1) throw Error(who + ": max batch must be at least 1");
  if (state_dim_ < 1 || states_.size() % static_cast<size_t>(state_dim_) != 0)
    throw Error(who + ": the pooled states are not rows of " + std::to_string(state_dim_) + " values");
  size_ = static_cast<int64_t>(states_.size()) / state_dim_;
  if (size_ == 0) throw Error(who + ": no state to search");
  if (distance_ == LookupDistance::Learned) {
    if (encoder_.empty()) throw Error(who + ": the learned distance was asked for but no distance encoder was given");
    if (encoder_.input_dim() != state_dim_)
      throw Error(who + ": the distance encoder takes " + std::to_string(encoder_.input_dim()) +
                  "-dimensional states, the pooled states have " + std::to_string(state_dim_));
    embed_dim_ = encoder_.output_dim();
    embedded_.resize(static_cast<size_t>(size_ * embed_dim_));
    std::vector<float> scratch(static_cast<size_t>(encoder_.scratch_floats(size_)));
    encoder_.forward(states_.data(), size_, embedded_.data(), scratch.data());
  } else {
    encoder_ = DenseNetwork{};
    if (euclidean_dims < 0 || euclidean_dims > state_dim_)
      throw Error(who + ": the Euclidean look-up's coordinates must number 0.." + std::to_string(state_dim_) +
                  " (0: all), got " + std::to_string(euclidean_dims));
    embed_dim_ = euclidean_dims > 0 ? euclidean_dims : state_dim_;
    embedded_.resize(static_cast<size_t>(size_ * embed_dim_));
    for (int64_t p = 0; p < size_; ++p)
      std::copy(state(p), state(p) + embed_dim_, embedded_.data() + p * embed_dim_);
  }
  // Block-major copy of the look-up vectors for the scan; padding never wins (+inf norm).
  const int64_t blocks = (size_ + kBlock - 1) / kBlock;
  blocks_.assign(static_cast<size_t>(blocks * kBlock * embed_dim_), 0.f);
  norms_.assign(static_cast<size_t>(blocks * kBlock), std::numeric_limits<float>::infinity());
  for (int64_t p = 0; p < size_; ++p) {
    for (int64_t k = 0; k < embed_dim_; ++k)
      blocks_[static_cast<size_t>(((p / kBlock) * embed_dim_ + k) * kBlock + p % kBlock)] = embedding(p)[k];
    norms_[static_cast<size_t>(p)] = squared_norm(embedding(p), embed_dim_);
  }
  query_.resize(static_cast<size_t>(max_batch_ * embed_dim_));
  scratch_.resize(static_cast<size_t>(encoder_.empty() ? 0 : encoder_.scratch_floats(max_batch_)));
}

float NearestStates::squared_distance(int64_t a, int64_t b) const {
  const float *x = embedding(a), *y = embedding(b);
  float d2 = 0;
  for (int64_t k = 0; k < embed_dim_; ++k) d2 += (x[k] - y[k]) * (x[k] - y[k]);
  return d2;
}

void NearestStates::embed(int64_t n, const float* states, float* out) {
  if (n < 1 || n > max_batch_)
    throw Error("nearest states: batch of " + std::to_string(n) + " outside 1.." + std::to_string(max_batch_));
  if (distance_ == LookupDistance::Learned)
    encoder_.forward(states, n, out, scratch_.data());
  else
    for (int64_t i = 0; i < n; ++i) std::copy(states + i * state_dim_, states + i * state_dim_ + embed_dim_, out + i * embed_dim_);
}

int64_t NearestStates::nearest_embedded(const float* query, float* squared) const {
  float best = 0;
  const int64_t blocks = (size_ + kBlock - 1) / kBlock;
  const int64_t best_index = argmin_scores(query, blocks_.data(), norms_.data(), blocks, embed_dim_, &best);
  if (squared) *squared = std::max(0.f, best + squared_norm(query, embed_dim_));
  return best_index;
}

int64_t NearestStates::nearest_embedded_by_full_scan(const float* query, float* squared) const {
  float best = std::numeric_limits<float>::infinity();
  int64_t best_index = 0;
  float scores[kBlock];
  const int64_t blocks = (size_ + kBlock - 1) / kBlock;
  for (int64_t b = 0; b < blocks; ++b) {
    block_scores(query, blocks_.data() + b * embed_dim_ * kBlock, norms_.data() + b * kBlock, embed_dim_, scores);
    for (int64_t j = 0; j < kBlock; ++j)
      if (scores[j] < best) {
        best = scores[j];
        best_index = b * kBlock + j;
      }
  }
  if (squared) *squared = std::max(0.f, best + squared_norm(query, embed_dim_));
  return best_index;
}

void NearestStates::nearest(int64_t n, const float* states, int64_t* indices, float* squared) {
  embed(n, states, query_.data());
  for (int64_t i = 0; i < n; ++i)
    indices[i] = nearest_embedded(query_.data() + i * embed_dim_, squared ? squared + i : nullptr);
}

void NearestStates::within_embedded(const float* query, float radius_squared, size_t max_count,
                                    std::vector<std::pair<float, int64_t>>& out) const {
  const size_t first = out.size();
  const float bound = radius_squared - squared_norm(query, embed_dim_);
  float scores[kBlock];
  const int64_t blocks = (size_ + kBlock - 1) / kBlock;
  for (int64_t b = 0; b < blocks; ++b) {
    block_scores(query, blocks_.data() + b * embed_dim_ * kBlock, norms_.data() + b * kBlock, embed_dim_, scores);
    for (int64_t j = 0; j < kBlock; ++j)
      if (scores[j] <= bound) out.push_back({std::max(0.f, scores[j] - bound + radius_squared), b * kBlock + j});
  }
  std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
  if (out.size() - first > max_count) out.resize(first + max_count);
}

}  // namespace fist
