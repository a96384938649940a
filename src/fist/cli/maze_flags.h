#pragma once
// The flags PointMaze's and AntMaze's generators share (`fist maze demos`, `fist antmaze demos`,
// their data commands), declared and read in one place so that the two tasks' commands agree.
#include <cstdint>
#include <string>

#include "fist/cli/args.h"
#include "fist/data/dataset.h"
#include "fist/envs/maze_layout.h"

namespace fist::cli {

// --layout: a built-in layout name or a layout file.
void add_layout_option(Args& args, const std::string& default_layout, const std::string& help);
MazeLayout layout_option(const Args& args);

// The demos' flags: --count, --seed, --noise (the task's default), --min-length, --max-steps,
// --precision.
struct MazeDemoFlags {
  int count = 0;
  uint64_t seed = 0;
  double noise = 0;
  int min_length = 0, max_steps = 0;
  Precision precision = Precision::Float32;
};
void add_maze_demo_options(Args& args, double default_noise);
MazeDemoFlags maze_demo_flags(const Args& args);

// Writes `data` to --out in the layout --format names (cli/dataset_flags.h), gzipped with `gzip`.
// A Minari folder's action_space is [-action_limit, action_limit] in every action dimension: the
// range the task's environment clips actions to (its Environment::action_range).
void write_maze_dataset(const Args& args, const Dataset& data, double action_limit, bool gzip = false);

}  // namespace fist::cli
