#pragma once
// The whole Kitchen data set on disk (docs/design.md, Kitchen data): one shard per combination,
// written atomically and kept when a run is killed (a rerun makes only the missing ones), on as
// many worker threads as asked; then the merged file, the pretraining set of each of the paper's
// tasks and its demonstrations, and a summary.
#include <cstdint>
#include <string>

#include "fist/data/hdf5_io.h"
#include "fist/tasks/kitchen/kitchen_data.h"

namespace fist {

struct KitchenDatasetConfig {
  int episodes_per_combination = 25;
  int combinations = 0;  // the first this many of the 24 combinations (0: all; fewer for tests)
  int demos = 10;  // per paper task, kept apart from the pretraining data (0: none are made)
  uint64_t seed = 0;
  int workers = 1;
  bool gzip = false;
  // kitchen_data, pretrain/task<k> and demos/task<k> in D4RL's layout (.h5 files) or Minari's
  // (folders); the shards are D4RL files either way.
  DatasetLayout layout = DatasetLayout::D4RL;
  bool progress = true;  // the progress line on stderr
  KitchenEpisodeConfig episode;
};

struct KitchenDatasetSummary {
  int64_t rows = 0, episodes = 0;
  int shards_made = 0, shards_kept = 0;
  double seconds = 0.0;
  std::string json;  // what <dir>/summary.json holds
};

// Writes under `dir`: shards/NN-<combination>.h5, kitchen_data.h5 (every combination),
// pretrain/task<k>.h5 (kitchen_data without the combinations that hold task k's excluded
// sub-task), demos/task<k>.h5 (`demos` episodes of task k's order, their own seeds, from the
// reset whatever the episodes' start noise), and summary.json (per combination: episodes, how
// many completed it, mean length; per sub-task: the expert's success in those contexts). Shards are reused when present and of this generator
// version and settings (their settings are kept in shards/settings.json).
KitchenDatasetSummary generate_kitchen_dataset(const std::string& dir, const KitchenDatasetConfig& config);

// The seed of paper task `task`'s demos (0-based) for a data seed: a stream of their own, never
// the pretraining episodes' seeds.
uint64_t kitchen_demo_seed(uint64_t seed, size_t task);

}  // namespace fist
