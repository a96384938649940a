#pragma once
// Top-down pictures of a maze with trajectories drawn on it (offline data, demos, rollouts),
// rendered with Cairo to PNG.
#include <array>
#include <string>
#include <vector>

#include "fist/data/dataset.h"
#include "fist/envs/maze_layout.h"

namespace fist {

using Path2D = std::vector<std::array<double, 2>>;  // qpos (x, y) points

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
  std::vector<std::array<double, 2>> points;  // qpos (x, y)
  std::array<double, 4> rgba{0.1, 0.6, 0.2, 1.0};
  bool cross = false;
};

struct MazePlotOptions {
  int cell_pixels = 48;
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

}  // namespace fist
