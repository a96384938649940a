#include "fist/cli/dataset_flags.h"

#include "fist/common/error.h"

namespace fist::cli {

void add_observation_keys_option(Args& args) {
  args.option("observation-keys", "",
              "Minari dictionary observations: the keys to flatten, in column order (e.g. observation,desired_goal; "
              "default: D4RL's flat observation for D4RL's datasets, docs/data.md)",
              "K1,K2");
}

ReadOptions read_options(const Args& args, bool load_infos) {
  ReadOptions options;
  options.load_infos = load_infos;
  const std::string text = args.str("observation-keys");
  size_t begin = 0;
  while (!text.empty() && begin <= text.size()) {
    const size_t comma = text.find(',', begin);
    const std::string key = text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    if (key.empty()) throw UsageError("--observation-keys: an empty key in '" + text + "' (expected K1,K2,...)");
    options.observation_keys.push_back(key);
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return options;
}

void add_format_option(Args& args, const std::string& what, const std::string& flag) {
  args.option(flag, "d4rl",
              "how --" + what + " is written: d4rl (one HDF5 file) or minari (Minari's dataset folder, "
              "DIR/data/main_data.hdf5 and metadata.json)",
              "d4rl|minari");
}

WriteOptions write_options(const Args& args, const std::vector<double>& action_low,
                           const std::vector<double>& action_high, const std::string& flag) {
  WriteOptions options;
  const std::string format = args.str(flag);
  if (format == "minari") {
    options.layout = DatasetLayout::Minari;
    options.action_low = action_low;
    options.action_high = action_high;
  } else if (format != "d4rl") {
    throw UsageError("--" + flag + " must be d4rl or minari, got '" + format + "'");
  }
  return options;
}

}  // namespace fist::cli
