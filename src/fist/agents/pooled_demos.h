#pragma once
// A dataset's demonstrations as the policy's look-up pools them (runtime/demo_states.h).
#include <vector>

#include "fist/data/dataset.h"
#include "fist/runtime/demo_states.h"

namespace fist {

// Every state of `episodes` in order, as float32, and each episode's length.
DemoStates pooled_demos(const Dataset& demos, const std::vector<Episode>& episodes);
// All of the dataset's episodes (split_episodes).
DemoStates pooled_demos(const Dataset& demos);

}  // namespace fist
