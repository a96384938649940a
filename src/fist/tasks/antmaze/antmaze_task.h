#pragma once
// AntMaze as a task of the pipeline (paper section 4, Table 4; docs/design.md, AntMaze): per
// region, offline data from the noisy goal-reaching controller on the LARGE maze with the region
// walled off (so it never enters the region), 10 demos into the region's target on the unblocked
// maze, evaluation from random free cells and from the demos' own first states, metrics episode
// length, success and falls, the noiseless controller for scale.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fist/envs/maze_layout.h"
#include "fist/evaluation/maze_plot.h"
#include "fist/experiments/task.h"

namespace fist {

using AntMazeRegion = MazeTaskRegion;  // targets: episodes succeed within 0.5 of the cell's centre

struct AntMazeTaskConfig {
  std::string name = "antmaze";  // the task's command word
  MazeLayout maze;               // where demos and evaluation run
  std::vector<AntMazeRegion> regions;
  bool paper_numbers = false;    // the paper's numbers apply (LARGE and its three regions only)
  int data_workers = 0;          // threads that generate the data; 0: one per core
  int demos = 10;
};

// The paper's AntMaze: LARGE with the Left, Right and Bottom regions (the PointMaze regions' cells).
AntMazeTaskConfig paper_antmaze_config();
std::unique_ptr<Task> make_antmaze_task(AntMazeTaskConfig config = paper_antmaze_config());

// Episodes of 1,001 rows in a budget's offline data (paper and quick 1,000: about D4RL's 1M rows).
int64_t antmaze_data_episodes(const std::string& budget);

// Start states (29 values): `count` random free cells outside the target's cell with D4RL's reset
// noise, drawn from `seed`.
std::vector<std::vector<double>> antmaze_random_starts(const MazeLayout& layout, MazeCell target, int count,
                                                       uint64_t seed);

// AntMaze's world (x, y) on the grid, for the maze pictures.
MazeGridFrame antmaze_grid_frame();

}  // namespace fist
