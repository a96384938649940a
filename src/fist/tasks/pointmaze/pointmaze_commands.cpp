// `fist maze ...`: layouts, offline data, demonstrations and pictures for PointMaze.
#include <cstdio>

#include <nlohmann/json.hpp>

#include "fist/cli/args.h"
#include "fist/cli/dataset_flags.h"
#include "fist/cli/maze_flags.h"
#include "fist/cli/commands.h"
#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/data/hdf5_io.h"
#include "fist/tasks/pointmaze/maze_data.h"
#include "fist/tasks/pointmaze/point_maze.h"
#include "fist/evaluation/maze_plot.h"

namespace fist::cli {
namespace {

int layout_command(const Argv& argv) {
  Args args("fist maze layout [--layout NAME|FILE]",
            "Prints a maze layout (rows are the x index, columns the y index), or lists the built-in ones.");
  args.option("layout", "", "a built-in layout name or a layout text file; empty lists the built-ins");
  if (!args.parse(argv)) return 0;
  if (args.str("layout").empty()) {
    for (const auto& name : MazeLayout::builtin_names()) {
      const auto m = MazeLayout::builtin(name);
      std::printf("%-15s %2d x %-2d  %3zu free cells\n", name.c_str(), m.rows(), m.cols(), m.free_cells().size());
    }
    std::printf("\nregions (demo targets in LARGE, skill data in the blocked layout):\n");
    for (const auto& r : maze_region_names()) {
      const auto& region = maze_region(r);
      std::printf("%-8s target cell (%d, %d), data layout %s\n", r.c_str(), region.target.row, region.target.col,
                  region.blocked_layout.c_str());
    }
    return 0;
  }
  const auto m = MazeLayout::resolve(args.str("layout"));
  std::fputs(m.to_string().c_str(), stdout);
  return 0;
}

int data_command(const Argv& argv) {
  Args args("fist maze data --out FILE [options]",
            "Generates offline PointMaze data as D4RL's maze2d generator does: one continuous noisy rollout "
            "of the waypoint controller with goal resampling, written in D4RL's HDF5 layout.");
  args.required("out", "output HDF5 file or Minari folder (written atomically); a JSON summary goes beside it (OUT.json)")
      .option("transitions", "4000000", "number of transitions (rows)")
      .option("seed", "0", "random seed")
      .option("noise", "0.5", "standard deviation of the Gaussian action noise")
      .option("episode-steps", "800", "steps before a new goal is drawn when the current one is not reached")
      .option("precision", "float32", "float32 or float64 storage")
      .flag("gzip", "compress the arrays with gzip")
      .flag("quiet", "no progress line");
  add_layout_option(args, "left-blocked", "maze the data is made in");
  add_format_option(args, "out");
  if (!args.parse(argv)) return 0;
  const auto layout = layout_option(args);
  MazeDataConfig c;
  c.transitions = args.integer("transitions");
  c.seed = args.seed("seed");
  c.action_noise = args.number("noise");
  c.max_episode_steps = static_cast<int>(args.integer("episode-steps"));
  c.precision = parse_precision(args.str("precision"));
  if (c.action_noise < 0) throw UsageError("--noise must be non-negative");

  Progress progress("maze data", c.transitions, "transitions", !args.is_set("quiet"));
  const Dataset data = generate_maze_data(layout, c, &progress);
  progress.finish();
  const double gen_seconds = progress.elapsed_seconds();
  Progress write_timer("write", 0, "files", false);
  write_maze_dataset(args, data, PointMaze::kActionLimit, args.is_set("gzip"));
  const double write_seconds = write_timer.elapsed_seconds();
  const auto episodes = split_episodes(data);
  const double total = gen_seconds + write_seconds;

  nlohmann::json summary = {
      {"command", "maze data"},
      {"layout", layout.name()},
      {"layout_text", layout.to_string()},
      {"transitions", c.transitions},
      {"episodes", episodes.size()},
      {"seed", c.seed},
      {"action_noise", c.action_noise},
      {"max_episode_steps", c.max_episode_steps},
      {"precision", args.str("precision")},
      {"gzip", args.is_set("gzip")},
      {"generate_seconds", gen_seconds},
      {"write_seconds", write_seconds},
      {"transitions_per_second", c.transitions / total},
  };
  write_text_atomically(args.str("out") + ".json", summary.dump(2) + "\n");
  std::printf("wrote %lld transitions in %zu episodes to %s: %.2f s generating + %.2f s writing = %.0f transitions/s\n",
              static_cast<long long>(c.transitions), episodes.size(), args.str("out").c_str(), gen_seconds,
              write_seconds, c.transitions / total);
  return 0;
}

int demos_command(const Argv& argv) {
  Args args("fist maze demos --region left|right|bottom --out FILE [options]",
            "Generates demonstrations of a region's task on the unblocked maze: random resets driven by the "
            "noisy waypoint controller to the region's target; short demos are discarded.");
  args.required("out", "output HDF5 file or Minari folder (written atomically)")
      .option("region", "left", "left, right or bottom: picks the target cell")
      .option("target", "", "X,Y target in qpos coordinates instead of a region's target cell")
      .flag("gzip", "compress the arrays with gzip");
  add_layout_option(args, "large", "maze the demos are made in");
  add_maze_demo_options(args, MazeDemoConfig().action_noise);
  add_format_option(args, "out");
  if (!args.parse(argv)) return 0;
  const auto layout = layout_option(args);
  MazeCell target = maze_region(args.str("region")).target;
  if (args.given("target")) {
    const auto p = args.point("target");
    target = layout.free_cell_of(p[0], p[1], "--target");
  }
  const MazeDemoFlags f = maze_demo_flags(args);
  MazeDemoConfig c;
  c.count = f.count;
  c.seed = f.seed;
  c.action_noise = f.noise;
  c.min_length = f.min_length;
  c.max_episode_steps = f.max_steps;
  c.precision = f.precision;
  const Dataset demos = generate_maze_demos(layout, target, c);
  write_maze_dataset(args, demos, PointMaze::kActionLimit, args.is_set("gzip"));
  const auto episodes = split_episodes(demos);
  std::printf("wrote %zu demos (%lld transitions; lengths", episodes.size(), static_cast<long long>(demos.size()));
  for (const auto& e : episodes) std::printf(" %lld", static_cast<long long>(e.length()));
  std::printf(") to %s\n", args.str("out").c_str());
  return 0;
}

int plot_command(const Argv& argv) {
  Args args("fist maze plot --out PNG [--data FILE] [--demos FILE] [--rollouts FILE] [options]",
            "Draws a top-down picture of a maze with trajectories from dataset files on it.");
  args.required("out", "output PNG file")
      .option("data", "", "offline dataset whose episodes are drawn thin and light")
      .option("data-episodes", "150", "how many episodes of --data to draw (evenly spaced)")
      .option("demos", "", "demonstrations, drawn bold")
      .option("rollouts", "", "policy rollouts, drawn in a third colour")
      .option("region", "", "mark this region's target (left, right, bottom)", "NAME")
      .option("target", "", "mark this X,Y target")
      .option("shade", "", "hatch the cells that this layout (e.g. left-blocked) walls off", "LAYOUT")
      .option("title", "", "title text")
      .option("cell-pixels", "56", "pixels per maze cell");
  add_layout_option(args, "large", "maze to draw");
  if (!args.parse(argv)) return 0;
  const auto layout = layout_option(args);
  std::vector<TrajectoryLayer> layers;
  auto load = [](const std::string& path, size_t max_paths, int stride) {
    const Dataset d = read_dataset(path);
    if (d.observation_dim() < 2) throw Error(path + ": observations need at least 2 columns (x, y) to draw");
    return episode_paths(d, split_episodes(d), max_paths, stride);
  };
  if (!args.str("data").empty()) {
    TrajectoryLayer l{"offline data episodes", load(args.str("data"), args.integer("data-episodes"), 4),
                      {0.35, 0.55, 0.85, 0.35}, 1.2, false};
    layers.push_back(std::move(l));
  }
  if (!args.str("demos").empty())
    layers.push_back({"demonstrations", load(args.str("demos"), 1000, 1), {0.85, 0.2, 0.15, 0.95}, 2.6, true});
  if (!args.str("rollouts").empty())
    layers.push_back({"policy rollouts", load(args.str("rollouts"), 1000, 1), {0.1, 0.6, 0.3, 0.8}, 1.8, true});
  MazePlotOptions o;
  o.title = args.str("title");
  o.cell_pixels = static_cast<int>(args.integer("cell-pixels"));
  if (!args.str("region").empty()) {
    const auto& t = maze_region(args.str("region")).target;
    o.targets.push_back({double(t.row), double(t.col)});
  }
  if (!args.str("shade").empty()) {
    const auto blocked = MazeLayout::resolve(args.str("shade"));
    for (const auto& c : layout.free_cells())
      if (blocked.is_wall(c.row, c.col)) o.shaded_cells.push_back(c);
    o.shaded_label = "walled off in " + blocked.name();
  }
  if (!args.str("target").empty()) o.targets.push_back(args.point("target"));
  render_maze_png(layout, layers, o, args.str("out"));
  std::printf("wrote %s\n", args.str("out").c_str());
  return 0;
}

}  // namespace

int maze_command(const Argv& argv) {
  return dispatch("fist maze",
                  {
                      {"layout", "print a layout or list the built-in ones", layout_command},
                      {"data", "generate offline data (D4RL maze2d generator)", data_command},
                      {"demos", "generate demonstrations of a region's task", demos_command},
                      {"plot", "draw a maze with trajectories to PNG", plot_command},
                  },
                  argv);
}

}  // namespace fist::cli
