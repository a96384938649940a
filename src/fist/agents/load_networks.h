#pragma once
// A trained skill model (and distance) read from their model.pt files straight into the plain
// networks the control loop runs, for callers that hold no torch (the command line, the Python
// module).
#include <cstdint>
#include <string>

#include "fist/runtime/fist_policy.h"

namespace fist {

// `distance_path` may be empty: the networks then have no distance encoder (Euclidean look-up only).
// The networks record the horizon the skills were trained on. Errors name the file at fault, and
// both files when the distance model reads states of another size than the skill model.
FistNetworks load_fist_networks(const std::string& skills_path, const std::string& distance_path = "");

// Throws fist::Error naming both files when their state sizes differ.
void check_distance_fits_skills(int64_t distance_state_dim, const std::string& distance_path, int64_t skills_state_dim,
                                const std::string& skills_path);

}  // namespace fist
