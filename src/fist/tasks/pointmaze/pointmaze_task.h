#pragma once
// PointMaze as a task of the pipeline (paper section 4, Table 4): per region, offline data from the
// noisy waypoint controller on the LARGE maze with the region walled off, 10 demos to the region's
// target on the unblocked maze, evaluation from random free cells and from the demos' own first
// states, metrics episode length and success, the waypoint oracle for scale.
#include <memory>

#include "fist/experiments/task.h"
#include "fist/envs/maze_layout.h"
#include "fist/tasks/pointmaze/maze_data.h"

namespace fist {

using PointMazeRegion = MazeTaskRegion;

struct PointMazeTaskConfig {
  std::string name = "pointmaze";  // the task's command word
  MazeLayout maze;                 // where demos and evaluation run
  std::vector<PointMazeRegion> regions;
  bool paper_numbers = false;      // the paper's numbers apply (LARGE and its three regions only)
};

// The paper's PointMaze: LARGE with the Left, Right and Bottom regions.
PointMazeTaskConfig paper_pointmaze_config();
std::unique_ptr<Task> make_pointmaze_task(PointMazeTaskConfig config = paper_pointmaze_config());

// The region's offline-data generator settings (the budget's size and the seed), shared by the
// data stage and the noisy-data ablation.
MazeDataConfig pointmaze_data_config(const Budget& budget, uint64_t seed);
// JSON text of every setting that changes generated data (the stage cache's key).
std::string maze_data_settings(const MazeLayout& layout, const MazeDataConfig& config);

// Start states (x, y, vx, vy): `count` free cells outside the target's cell with D4RL's reset
// noise, drawn from `seed`; and the first state of every demo.
std::vector<std::vector<double>> maze_random_starts(const MazeLayout& layout, MazeCell target, int count, uint64_t seed);
std::vector<std::vector<double>> maze_demo_starts(const Dataset& demos);

// The task's methods that need the maze: FIST with the waypoint-oracle look-ahead, and FIST with
// skills from far noisier data (pointmaze_methods.cpp).
Method fist_oracle_method(const PointMazeTaskConfig& task);
Method fist_noisy_data_method(const PointMazeTaskConfig& task);
// The region named `name` of `task`; throws fist::Error naming the known ones.
const PointMazeRegion& find_region(const PointMazeTaskConfig& task, const std::string& name);

}  // namespace fist
