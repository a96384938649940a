#pragma once
// A fixed pool of states searched by distance: the learned ||h(s) - h(s')||^2 (h the distance
// encoder) or plain squared Euclidean distance. The look-up vectors are stored block-major for a
// vectorised scan; memory is allocated at construction and queries allocate nothing. The demo
// look-up (demo_lookup.h) and the replay graph (replay_graph.h) search with it.
#include <cstdint>
#include <string>
#include <vector>

#include "fist/runtime/dense_network.h"

namespace fist {

enum class LookupDistance { Learned, Euclidean };

class NearestStates {
 public:
  // `states` is [P, state_dim] row-major. `encoder` is h(s) (needed for Learned; ignored for
  // Euclidean). Up to `max_batch` queries at once. `who` names the owner in error messages.
  // `euclidean_dims` > 0 measures the Euclidean distance over the states' first that many
  // coordinates only (a maze's x, y); 0 over all of them.
  NearestStates(std::vector<float> states, int64_t state_dim, LookupDistance distance, DenseNetwork encoder,
                int64_t max_batch, const std::string& who, int64_t euclidean_dims = 0);

  int64_t size() const { return size_; }
  int64_t state_dim() const { return state_dim_; }
  int64_t embed_dim() const { return embed_dim_; }
  LookupDistance distance() const { return distance_; }
  const float* state(int64_t index) const { return states_.data() + index * state_dim_; }
  // The look-up vector of pooled state `index`: h(s), or s (its first euclidean_dims) for Euclidean.
  const float* embedding(int64_t index) const { return embedded_.data() + index * embed_dim_; }
  // Squared distance between pooled states `a` and `b` under the pool's distance.
  float squared_distance(int64_t a, int64_t b) const;

  // Look-up vectors of `n` states [n, S] into `out` [n, embed_dim] (n <= max_batch).
  void embed(int64_t n, const float* states, float* out);
  // Indices of the pooled states nearest to `n` states [n, S] (n <= max_batch); with `squared`, their
  // squared distances too.
  void nearest(int64_t n, const float* states, int64_t* indices, float* squared = nullptr);
  // The same for look-up vectors already embedded: the first pooled state among equal distances.
  int64_t nearest_embedded(const float* query, float* squared = nullptr) const;
  // The same by the plain scan (every score written out, then compared in index order): the
  // reference nearest_embedded's register-held minimum is tested and benchmarked against.
  int64_t nearest_embedded_by_full_scan(const float* query, float* squared = nullptr) const;
  // Pooled states within squared distance `radius_squared` of look-up vector `query`, as
  // (squared distance, index), nearest first, at most `max_count` of them (appended to `out`).
  void within_embedded(const float* query, float radius_squared, size_t max_count,
                       std::vector<std::pair<float, int64_t>>& out) const;

 private:
  int64_t state_dim_, max_batch_, size_ = 0, embed_dim_ = 0;
  LookupDistance distance_;
  DenseNetwork encoder_;
  std::vector<float> states_;    // [P, S]
  std::vector<float> embedded_;  // [P, E]
  std::vector<float> blocks_;    // look-up vectors block-major [P/64][E][64], for the vectorised scan
  std::vector<float> norms_;     // [P rounded up to 64] squared norms; +inf for the padding
  std::vector<float> query_, scratch_;
};

}  // namespace fist
