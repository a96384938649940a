#pragma once
// The demonstrations a policy looks up, as the control loop holds them: every demo state pooled in
// demo order (float32) and each demo's length. agents/pooled_demos.h makes them from a dataset; a
// policy bundle (runtime/policy_bundle.h) stores them as they are.
#include <cstdint>
#include <vector>

namespace fist {

struct DemoStates {
  std::vector<float> states;     // [P, state_dim] row-major
  int64_t state_dim = 0;
  std::vector<int64_t> lengths;  // steps of each demo, in order; they sum to P
  int64_t size() const { return state_dim > 0 ? static_cast<int64_t>(states.size()) / state_dim : 0; }
};

// Throws fist::Error naming `who` when the lengths do not add up to the pooled states, a demo is
// empty, or no state is pooled.
void check_demo_states(const DemoStates& demos, const char* who);

}  // namespace fist
