#include "fist/runtime/demo_lookup.h"

#include <algorithm>
#include <string>

#include "fist/common/error.h"

namespace fist {

void check_demo_states(const DemoStates& demos, const char* who) {
  if (demos.state_dim < 1 || demos.states.empty()) throw Error(std::string(who) + ": the demonstrations hold no state");
  if (static_cast<int64_t>(demos.states.size()) % demos.state_dim != 0)
    throw Error(std::string(who) + ": " + std::to_string(demos.states.size()) + " pooled values are not a whole number of " +
                std::to_string(demos.state_dim) + "-dimensional states");
  int64_t total = 0;
  for (size_t d = 0; d < demos.lengths.size(); ++d) {
    if (demos.lengths[d] < 1) throw Error(std::string(who) + ": demo " + std::to_string(d) + " has no step");
    total += demos.lengths[d];
  }
  if (total != demos.size())
    throw Error(std::string(who) + ": the demos' lengths add up to " + std::to_string(total) + " steps, but " +
                std::to_string(demos.size()) + " states are pooled");
}

DemoLookup::DemoLookup(const DemoStates& demos, int64_t horizon, LookupDistance distance, DenseNetwork encoder,
                       int64_t max_batch, int64_t euclidean_dims)
    : horizon_(horizon >= 1 ? horizon : throw Error("demo look-up: horizon must be at least 1")),
      pool_((check_demo_states(demos, "demo look-up"), demos.states), demos.state_dim, distance, std::move(encoder),
            max_batch, "demo look-up", euclidean_dims) {
  // Remember where each demo ends, for the look-ahead.
  int64_t first = 0;
  for (const int64_t length : demos.lengths) {
    for (int64_t t = 0; t < length; ++t) {
      lookahead_.push_back(first + std::min(t + horizon_, length - 1));
      steps_to_end_.push_back(length - 1 - t);
    }
    first += length;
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
