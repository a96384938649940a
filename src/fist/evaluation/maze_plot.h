#pragma once
// Top-down pictures of a maze with trajectories drawn on it (offline data, demos, rollouts),
// rendered with Cairo to PNG. Positions are in the task's world coordinates; a grid frame says how
// they lie on the layout's grid (PointMaze and AntMaze place the same grid differently).
#include <array>
#include <string>
#include <vector>

#include "fist/data/dataset.h"
#include "fist/envs/maze_layout.h"
#include "fist/evaluation/rollout.h"

namespace fist {

using Path2D = std::vector<std::array<double, 2>>;  // world (x, y) points

// World (x, y) on the grid: continuous row = row_x x + row_y y + row0, column = col_x x + col_y y +
// col0, where cell (i, j) spans rows i +- 0.5 and columns j +- 0.5. The default is PointMaze's
// (D4RL maze2d: row i is x, and cell (i, j)'s centre is at qpos (i - 0.2, j - 0.2)).
struct MazeGridFrame {
  double row_x = 1, row_y = 0, row0 = 0.2;
  double col_x = 0, col_y = 1, col0 = 0.2;
};

struct TrajectoryLayer {
  std::string label;
  std::vector<Path2D> paths;
  std::array<double, 4> rgba{0.2, 0.4, 0.9, 1.0};
  double line_width = 2.0;  // pixels
  bool mark_ends = false;   // a dot at each start, a ring at each end
};

// Points drawn over the trajectories: dots, or crosses (e.g. the start states that failed).
struct PointMarkers {
  std::string label;
  std::vector<std::array<double, 2>> points;  // world (x, y)
  std::array<double, 4> rgba{0.1, 0.6, 0.2, 1.0};
  bool cross = false;
};

struct MazePlotOptions {
  int cell_pixels = 48;
  MazeGridFrame frame;
  std::string title;
  std::vector<std::array<double, 2>> targets;  // drawn as stars
  // Free cells drawn tinted and hatched: e.g. the cells a blocked layout removes from the skill data.
  std::vector<MazeCell> shaded_cells;
  std::string shaded_label = "blocked in the offline data";
  std::vector<PointMarkers> markers;
};

void render_maze_png(const MazeLayout& layout, const std::vector<TrajectoryLayer>& layers,
                     const MazePlotOptions& options, const std::string& path);

// The (x, y) paths of up to `max_paths` episodes (evenly spaced through the data), each point
// every `stride` rows.
std::vector<Path2D> episode_paths(const Dataset& data, const std::vector<Episode>& episodes, size_t max_paths,
                                  int stride = 1);

// The rollouts picture of a maze task: the demos and run 0 from every start over `maze`, the cells
// `data_layout` walls off hatched, `target` starred, and every start marked solved (the metric at
// `success_metric` is 1 in every run) or failed. `plot` gives the title, the grid frame and any
// markers of the task's own (drawn after the starts').
void render_maze_rollouts_png(const MazeLayout& maze, const MazeLayout& data_layout, const std::array<double, 2>& target,
                              const Dataset& demos, const Rollouts& rollouts, size_t success_metric,
                              MazePlotOptions plot, const std::string& path);

}  // namespace fist
