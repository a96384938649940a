#pragma once
// The flags for the dataset files a command reads and writes, shared by every command that takes
// one: how Minari's dictionary observations are flattened, and which layout an output is written in
// (docs/data.md).
#include <string>
#include <vector>

#include "fist/cli/args.h"
#include "fist/data/hdf5_io.h"

namespace fist::cli {

// --observation-keys K1,K2: the keys a Minari dictionary observation is flattened from.
void add_observation_keys_option(Args& args);
// ReadOptions with --observation-keys applied.
ReadOptions read_options(const Args& args, bool load_infos = true);

// --format d4rl|minari (or the flag named `flag`) for the dataset written to --`what`.
void add_format_option(Args& args, const std::string& what, const std::string& flag = "format");
// WriteOptions with that flag applied; `action_low` and `action_high` bound the Minari
// action_space (the task's action range). The caller sets gzip.
WriteOptions write_options(const Args& args, const std::vector<double>& action_low = {},
                           const std::vector<double>& action_high = {}, const std::string& flag = "format");

}  // namespace fist::cli
