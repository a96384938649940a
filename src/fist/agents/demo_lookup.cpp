#include "fist/agents/demo_lookup.h"

#include <algorithm>

#include "fist/common/error.h"

namespace fist {

std::vector<float> DemoLookup::pooled_states(const Dataset& demos, const std::vector<Episode>& demo_episodes) {
  std::vector<float> pool;
  for (const auto& e : demo_episodes)
    for (int64_t t = e.begin; t < e.end; ++t)
      for (int64_t k = 0; k < demos.observation_dim(); ++k) pool.push_back(static_cast<float>(demos.observations.at(t, k)));
  if (pool.empty()) throw Error("demo look-up: the demonstrations hold no state");
  return pool;
}

DemoLookup::DemoLookup(const Dataset& demos, const std::vector<Episode>& demo_episodes, int64_t horizon,
                       LookupDistance distance, DenseNetwork encoder, int64_t max_batch, int64_t euclidean_dims)
    : horizon_(horizon),
      pool_((horizon >= 1 ? pooled_states(demos, demo_episodes)
                          : throw Error("demo look-up: horizon must be at least 1")),
            demos.observation_dim(), distance, std::move(encoder), max_batch, "demo look-up", euclidean_dims) {
  // Remember where each demo ends, for the look-ahead.
  for (const auto& e : demo_episodes) {
    const int64_t first = static_cast<int64_t>(lookahead_.size());
    for (int64_t t = e.begin; t < e.end; ++t) {
      lookahead_.push_back(first + std::min(t - e.begin + horizon_, e.length() - 1));
      steps_to_end_.push_back(e.end - 1 - t);
    }
  }
  query_.resize(static_cast<size_t>(state_dim()));
}

int64_t DemoLookup::nearest(const double* state) {
  for (int64_t k = 0; k < state_dim(); ++k) query_[static_cast<size_t>(k)] = static_cast<float>(state[k]);
  int64_t index = 0;
  nearest(1, query_.data(), &index);
  return index;
}

}  // namespace fist
