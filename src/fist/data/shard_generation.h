#pragma once
// Generating a large data set as shards on several worker threads: each shard is written
// atomically and kept when a run is killed, so a rerun makes only the missing ones; shards made
// with other settings are never mixed in (the settings are kept beside them in settings.json).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fist/data/dataset.h"

namespace fist {

struct ShardPlan {
  std::string dir;                 // shards/<name>.h5 and shards/settings.json go here
  std::string settings_json;       // a JSON object; must match the one already there, if any
  std::vector<std::string> names;  // one per shard, file names without ".h5"
  int workers = 1;
  bool gzip = false;
  std::string label = "data";      // names the data in progress lines and errors
  std::string unit = "episodes";   // what `count` counts, for the progress line
  std::vector<int64_t> units;      // per shard, how many `count` calls it makes (the progress line's total)
  bool progress = true;            // the progress line on stderr
};

struct ShardRun {
  std::vector<std::string> paths;  // every shard's file, in plan order
  int made = 0, kept = 0;
};

// Makes the missing shards with `make(k, count)` (shard k; it calls `count()` once per unit done),
// `plan.workers` at a time. The first error stops the other workers after their shard and is
// rethrown; finished shards stay.
using ShardMaker = std::function<Dataset(size_t shard, const std::function<void()>& count)>;
ShardRun generate_shards(const ShardPlan& plan, const ShardMaker& make);

}  // namespace fist
