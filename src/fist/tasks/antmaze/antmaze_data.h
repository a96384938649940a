#pragma once
// AntMaze's offline data and demonstrations, made by the goal-reaching controller with action noise
// as D4RL's antmaze-*-diverse data (docs/design.md, AntMaze data): 1,001-step episodes from random
// free-cell starts to random goals, D4RL's keys, and whether the ant had fallen on each row.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "fist/data/dataset.h"
#include "fist/data/hdf5_io.h"
#include "fist/envs/maze_layout.h"
#include "fist/tasks/antmaze/ant_controller.h"

namespace fist {

class AntMazeModel;

// Part of every cached data stage's key: bump when a change to the generator changes its data.
constexpr int kAntMazeDataGeneratorVersion = 3;
constexpr int kAntMazeDemoGeneratorVersion = 3;

struct AntMazeEpisodeConfig {
  int rows = 1001;            // per episode; the last is a timeout (D4RL's 1,001)
  double action_noise = 0.2;  // N(0, sd^2) on every action element, then clipped
  Precision precision = Precision::Float32;
  AntNavigatorConfig navigator;
};

// Episodes first .. first + count - 1 on `model`'s layout. Episode e draws everything from
// derive_seed(seed, e): a random free-cell start (D4RL's reset noise) and a goal at a random point
// of another random free cell (its centre + U(0, 1) per axis), then `rows` controller steps.
// Keys: observations (29), actions (8), rewards (1 within 0.5 of the goal), terminals (0),
// timeouts (the episode's last row), infos/goal, infos/qpos, infos/qvel, infos/fallen (1 where the
// torso is below AntMaze::kFallenHeight). `on_episode` is called after each episode.
Dataset generate_antmaze_episodes(const std::shared_ptr<const AntMazeModel>& model, int64_t first, int64_t count,
                                  uint64_t seed, const AntMazeEpisodeConfig& config,
                                  const std::function<void()>& on_episode = {});

struct AntMazeDataConfig {
  int64_t episodes = 1000;         // x 1,001 rows: about D4RL's 1M
  int64_t episodes_per_shard = 50;
  uint64_t seed = 0;
  int workers = 1;
  bool gzip = false;
  // antmaze_data in D4RL's layout (antmaze_data.h5) or Minari's (the folder antmaze_data); the
  // shards are D4RL files either way.
  DatasetLayout layout = DatasetLayout::D4RL;
  bool progress = true;  // the progress line on stderr
  AntMazeEpisodeConfig episode;
};

struct AntMazeDataSummary {
  int64_t rows = 0, episodes = 0;
  int64_t reached = 0;        // episodes that came within 0.5 of their goal
  int64_t fell = 0;           // episodes in which the ant fell
  double mean_steps_to_goal = 0;
  int shards_made = 0, shards_kept = 0;
  double seconds = 0;
  std::string json;           // what <dir>/summary.json holds
};

// Writes under `dir`: shards/NNN.h5 (episodes_per_shard episodes each, made on `workers`
// threads, kept when a run is killed and reused by a rerun with the same settings),
// antmaze_data.h5 (all of them in order) and summary.json. The result does not depend on workers.
AntMazeDataSummary generate_antmaze_dataset(const MazeLayout& layout, const std::string& dir,
                                            const AntMazeDataConfig& config);

struct AntMazeDemoConfig {
  int count = 10;
  uint64_t seed = 0;
  int max_steps = 1000;      // a demo that has not arrived by then is discarded
  int min_length = 100;      // shorter demos are discarded (they started too close)
  int max_attempts = 10000;
  double action_noise = 0.2;
  Precision precision = Precision::Float32;
  AntNavigatorConfig navigator;
};

// `count` demos on `layout` from random starts in cells that are free in `start_layout` (the
// blocked layout: outside the region) to the centre of `target_cell`, with the same noisy
// controller; each ends on the row where the ant arrives within 0.5 (a terminal).
Dataset generate_antmaze_demos(const MazeLayout& layout, const MazeLayout& start_layout, const MazeCell& target_cell,
                               const AntMazeDemoConfig& config);

}  // namespace fist
