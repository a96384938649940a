#pragma once
// The non-parametric half of FIST (Algorithm 1; docs/design.md, FIST policy): every demo state pooled, the pooled state
// nearest to a query under the learned distance ||h(s) - h(s')||^2 or plain Euclidean distance,
// and the state H steps later in the same demo (clamped to its last state). Shared by FIST, the
// SPiRL look-up ablations and Goal-BC. Memory is allocated at construction; queries allocate nothing.
#include <cstdint>
#include <vector>

#include "fist/agents/dense_network.h"
#include "fist/data/dataset.h"

namespace fist {

enum class LookupDistance { Learned, Euclidean };

class DemoLookup {
 public:
  // `encoder` is h(s) (needed for Learned; ignored for Euclidean). Up to `max_batch` queries at once.
  DemoLookup(const Dataset& demos, const std::vector<Episode>& demo_episodes, int64_t horizon,
             LookupDistance distance, DenseNetwork encoder, int64_t max_batch);

  int64_t state_dim() const { return state_dim_; }
  int64_t horizon() const { return horizon_; }
  LookupDistance distance() const { return distance_; }
  int64_t size() const { return pool_size_; }
  // Pooled indices of the states nearest to `n` float states [n, S] (n <= max_batch).
  void nearest(int64_t n, const float* states, int64_t* indices);
  // The same for one double state.
  int64_t nearest(const double* state);
  // The pooled index H steps after `index` within its demo, clamped to the demo's last state.
  int64_t lookahead_index(int64_t index) const { return lookahead_[static_cast<size_t>(index)]; }
  const float* state(int64_t index) const { return pool_.data() + index * state_dim_; }

 private:
  int64_t nearest_embedded(const float* query) const;

  int64_t state_dim_, horizon_, max_batch_, pool_size_ = 0, embed_dim_ = 0;
  LookupDistance distance_;
  DenseNetwork encoder_;
  std::vector<float> pool_;         // [P, S] demo states
  std::vector<float> pool_blocks_;  // look-up vectors block-major [P/64][E][64], for the vectorised scan
  std::vector<float> pool_norms_;   // [P rounded up to 64] squared norms; +inf for the padding
  std::vector<int64_t> lookahead_;  // [P]
  std::vector<float> query_, embedded_, scratch_;
};

}  // namespace fist
