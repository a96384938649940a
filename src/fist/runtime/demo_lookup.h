#pragma once
// The non-parametric half of FIST (Algorithm 1; docs/design.md, FIST policy): every demo state pooled, the pooled state
// nearest to a query under the learned distance ||h(s) - h(s')||^2 or plain Euclidean distance,
// and the state H steps later in the same demo (clamped to its last state). Shared by FIST, the
// SPiRL look-up ablations and Goal-BC. Memory is allocated at construction; queries allocate nothing.
#include <cstdint>
#include <vector>

#include "fist/runtime/dense_network.h"
#include "fist/runtime/nearest_states.h"
#include "fist/runtime/demo_states.h"

namespace fist {

class DemoLookup {
 public:
  // `encoder` is h(s) (needed for Learned; ignored for Euclidean). Up to `max_batch` queries at once.
  // `euclidean_dims`: the Euclidean distance over the first that many coordinates (0: all).
  DemoLookup(const DemoStates& demos, int64_t horizon, LookupDistance distance, DenseNetwork encoder,
             int64_t max_batch, int64_t euclidean_dims = 0);

  int64_t state_dim() const { return pool_.state_dim(); }
  int64_t horizon() const { return horizon_; }
  LookupDistance distance() const { return pool_.distance(); }
  int64_t size() const { return pool_.size(); }
  // Pooled indices of the states nearest to `n` float states [n, S] (n <= max_batch); with
  // `squared`, their squared distances too.
  void nearest(int64_t n, const float* states, int64_t* indices, float* squared = nullptr) {
    pool_.nearest(n, states, indices, squared);
  }
  // The same for one double state.
  int64_t nearest(const double* state);
  // The pooled index H steps after `index` within its demo, clamped to the demo's last state.
  int64_t lookahead_index(int64_t index) const { return lookahead_[static_cast<size_t>(index)]; }
  // Steps from pooled state `index` to the end of its demo.
  int64_t steps_to_end(int64_t index) const { return steps_to_end_[static_cast<size_t>(index)]; }
  const float* state(int64_t index) const { return pool_.state(index); }
  const NearestStates& pool() const { return pool_; }
  // Look-up vectors of `n` float states [n, S] (n <= max_batch): h(s), or s for Euclidean.
  void embed(int64_t n, const float* states, float* out) { pool_.embed(n, states, out); }

 private:
  int64_t horizon_;
  std::vector<int64_t> lookahead_, steps_to_end_;  // [P]
  NearestStates pool_;
  std::vector<float> query_;
};

}  // namespace fist
