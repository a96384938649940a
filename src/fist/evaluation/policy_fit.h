#pragma once
// Whether a policy, a model file or a data file fits an environment's sizes. A policy trusts the
// arrays it is handed (plain pointers, sized by its own networks), so a model of another task must
// be refused before the first step: otherwise it reads past the observation or writes past the
// action buffer.
#include <cstdint>
#include <string>

#include "fist/envs/environment.h"

namespace fist {

// Throws fist::Error naming `what` (a model file, a data file, or what the policy is),
// `environment` (the task) and both sizes when `what`'s observations or actions have another size
// than the environment's. An action size of -1 is not checked (a distance model reads states only).
void check_sizes_fit(const std::string& what, int64_t observation_size, int64_t action_size, const Environment& env,
                     const std::string& environment);

}  // namespace fist
