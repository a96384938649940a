#include "fist/agents/pooled_demos.h"

namespace fist {

DemoStates pooled_demos(const Dataset& demos, const std::vector<Episode>& episodes) {
  DemoStates pooled;
  pooled.state_dim = demos.observation_dim();
  for (const auto& e : episodes) {
    if (e.length() < 1) continue;
    for (int64_t t = e.begin; t < e.end; ++t)
      for (int64_t k = 0; k < pooled.state_dim; ++k)
        pooled.states.push_back(static_cast<float>(demos.observations.at(t, k)));
    pooled.lengths.push_back(e.length());
  }
  return pooled;
}

DemoStates pooled_demos(const Dataset& demos) { return pooled_demos(demos, split_episodes(demos)); }

}  // namespace fist
