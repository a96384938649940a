#include "fist/cli/maze_flags.h"

#include <cstdio>
#include <vector>

#include "fist/cli/dataset_flags.h"
#include "fist/common/error.h"
#include "fist/data/hdf5_io.h"

namespace fist::cli {

void add_layout_option(Args& args, const std::string& default_layout, const std::string& help) {
  args.option("layout", default_layout, help + ": a built-in layout name or a layout file");
}

MazeLayout layout_option(const Args& args) { return MazeLayout::resolve(args.str("layout")); }

void add_maze_demo_options(Args& args, double default_noise) {
  char noise[32];
  std::snprintf(noise, sizeof noise, "%g", default_noise);
  args.option("count", "10", "number of demonstrations")
      .option("seed", "0", "random seed")
      .option("noise", noise, "N(0, sd^2) added to every action element")
      .option("min-length", "100", "discard demos shorter than this many steps")
      .option("max-steps", "1000", "discard demos that have not arrived after this many steps")
      .option("precision", "float32", "float32 or float64 storage");
}

MazeDemoFlags maze_demo_flags(const Args& args) {
  MazeDemoFlags f;
  f.count = static_cast<int>(args.integer("count"));
  f.seed = args.seed("seed");
  f.noise = args.number("noise");
  if (f.noise < 0) throw UsageError("--noise must be non-negative, got " + args.str("noise"));
  f.min_length = static_cast<int>(args.integer("min-length"));
  f.max_steps = static_cast<int>(args.integer("max-steps"));
  f.precision = parse_precision(args.str("precision"));
  return f;
}

void write_maze_dataset(const Args& args, const Dataset& data, double action_limit, bool gzip) {
  const std::vector<double> low(static_cast<size_t>(data.action_dim()), -action_limit);
  const std::vector<double> high(static_cast<size_t>(data.action_dim()), action_limit);
  WriteOptions w = write_options(args, low, high);
  w.gzip = gzip;
  write_dataset(args.str("out"), data, w);
}

}  // namespace fist::cli
