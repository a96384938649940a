#pragma once
// A trained skill model (and distance) read from their model.pt files straight into the plain
// networks the control loop runs, for callers that hold no torch (the command line, the Python
// module).
#include <string>

#include "fist/agents/fist_policy.h"

namespace fist {

// `distance_path` may be empty: the networks then have no distance encoder (Euclidean look-up only).
// Errors name the file at fault.
FistNetworks load_fist_networks(const std::string& skills_path, const std::string& distance_path = "");

}  // namespace fist
