#pragma once
// Summaries of a loaded dataset for `fist dataset info`: a readable report and a JSON object with
// the same facts (sizes, precision, episode lengths, per-dimension statistics, info keys).
#include <nlohmann/json_fwd.hpp>  // the light forward header; include <nlohmann/json.hpp> to use the result
#include <string>
#include <vector>

#include "fist/data/dataset.h"

namespace fist {

// Multi-line text: rows, observation/action dimensions, precision, episodes and their lengths
// (min/mean/max), terminal/timeout counts, rewards, min/mean/max of every observation and action
// dimension, and the infos keys with their widths. `path` is only shown.
std::string describe_dataset(const std::string& path, const Dataset& data, const std::vector<Episode>& episodes);

// The same facts as a JSON object (keys: path, rows, observation_dim, action_dim, precision,
// dataset_id and observation_keys[{key, columns}] when known, final_observations (bool), terminals, timeouts, episodes{count, length{min, mean, max}}, rewards{min, mean, max, sum},
// observations[]/actions[] of {min, mean, max} per dimension, infos{name: columns}).
nlohmann::json dataset_summary_json(const std::string& path, const Dataset& data, const std::vector<Episode>& episodes);

}  // namespace fist
