// `fist antmaze ...`: the AntMaze ant, its goal-reaching controller and its data.
#include <algorithm>
#include <cstdio>
#include <string>
#include <thread>

#include "fist/cli/args.h"
#include "fist/cli/dataset_flags.h"
#include "fist/cli/maze_flags.h"
#include "fist/cli/commands.h"
#include "fist/common/atomic_file.h"
#include "fist/common/progress.h"
#include "fist/data/hdf5_io.h"
#include "fist/tasks/antmaze/ant_controller.h"
#include "fist/tasks/antmaze/ant_maze.h"
#include "fist/tasks/antmaze/antmaze_data.h"

namespace fist::cli {
namespace {

int default_workers() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

// The trot's and the route's settings, shared by every command that walks the controller.
void add_navigator_options(Args& args) {
  const AntNavigatorConfig d;
  args.option("hip-amplitude", format_number(d.gait.hip_amplitude), "rad, of the hip swing along the walking direction")
      .option("gait-frequency", format_number(d.gait.frequency), "Hz: scales the hip velocities when the phase is read")
      .option("phase-lead", format_number(d.gait.phase_lead), "rad: hips are driven toward the phase this far ahead")
      .option("ankle-stance", format_number(d.gait.ankle_stance), "rad: the ankle in stance (foot pressed down)")
      .option("ankle-swing", format_number(d.gait.ankle_swing), "rad: the ankle in swing (foot lifted)")
      .option("turn-gain", format_number(d.gait.turn_gain),
              "rad of hip swing per rad the walking direction lies off the torso's nearest axis (0: no turning)")
      .option("reach-radius", format_number(d.reach_radius), "m: a waypoint this near counts as reached");
}

AntNavigatorConfig navigator_config(const Args& args) {
  AntNavigatorConfig c;
  c.gait.hip_amplitude = args.number("hip-amplitude");
  c.gait.frequency = args.number("gait-frequency");
  c.gait.phase_lead = args.number("phase-lead");
  c.gait.ankle_stance = args.number("ankle-stance");
  c.gait.ankle_swing = args.number("ankle-swing");
  c.gait.turn_gain = args.number("turn-gain");
  c.reach_radius = args.number("reach-radius");
  return c;
}

int controller_command(const Argv& argv) {
  Args args("fist antmaze controller [--pairs N] [--noise SD] [options]",
            "Measures the goal-reaching controller (a trot steered along the maze's grid) between random "
            "start-goal pairs: success within the step cap, falls, steps and walking speed.");
  add_layout_option(args, "large", "maze layout");
  args.option("pairs", "200", "random start-goal pairs (start and goal in different free cells)")
      .option("seed", "1", "random seed (pair p draws from derive_seed(seed, p))")
      .option("noise", "0", "N(0, sd^2) added to every action element (the data uses 0.2)")
      .option("max-steps", "1000", "steps per pair (0.1 s each)")
      .option("workers", std::to_string(default_workers()), "threads, each running whole pairs")
      .option("json", "", "write the summary and every pair here (JSON)")
      .flag("list", "print every pair, not only the failed ones")
      .flag("quiet", "no progress line");
  add_navigator_options(args);
  if (!args.parse(argv)) return 0;
  const MazeLayout layout = layout_option(args);
  AntNavigatorTrialConfig c;
  c.pairs = static_cast<int>(args.integer("pairs"));
  c.seed = args.seed("seed");
  c.action_noise = args.number("noise");
  c.max_steps = static_cast<int>(args.integer("max-steps"));
  c.workers = static_cast<int>(args.integer("workers"));
  c.navigator = navigator_config(args);
  Progress progress("controller", c.pairs, "pairs", !args.is_set("quiet"));
  const AntNavigatorTrialSummary s = run_ant_navigator_trials(layout, c, &progress);
  progress.finish();
  for (size_t p = 0; p < s.trials.size(); ++p) {
    const auto& t = s.trials[p];
    if (t.success && !t.fell && !args.is_set("list")) continue;
    std::printf("pair %zu: start (%.2f, %.2f) goal (%.2f, %.2f), %d cells: %s%s after %d steps\n", p, t.start[0],
                t.start[1], t.goal[0], t.goal[1], t.route_cells, t.success ? "reached" : "not reached",
                t.fell ? ", fell" : "", t.steps);
  }
  std::printf("maze %s, %zu pairs, noise %.2f: success %.3f, falls %.3f, mean steps to the goal %.1f, "
              "mean speed %.3f m/s (%.1f s)\n",
              layout.name().c_str(), s.trials.size(), c.action_noise, s.success_rate, s.fall_rate,
              s.mean_steps_success, s.mean_speed, s.seconds);
  if (!args.str("json").empty()) write_text_atomically(args.str("json"), s.json());
  return 0;
}

int data_command(const Argv& argv) {
  Args args("fist antmaze data --out DIR [--layout NAME|FILE] [--episodes N] [options]",
            "Generates AntMaze offline data as D4RL's antmaze-*-diverse: episodes of 1,001 steps from random "
            "free-cell starts to random goals, the controller's actions with N(0, 0.2^2) noise. Shards are "
            "kept when killed, and a rerun makes only the missing ones; writes DIR/antmaze_data.h5 and "
            "DIR/summary.json.");
  add_layout_option(args, "large", "maze layout (e.g. left-blocked)");
  args.required("out", "output folder")
      .option("episodes", "1000", "episodes (x 1,001 rows: about 1M rows)")
      .option("rows", "1001", "rows per episode")
      .option("noise", "0.2", "N(0, sd^2) added to every action element")
      .option("seed", "0", "random seed (episode e draws from derive_seed(seed, e))")
      .option("episodes-per-shard", "50", "episodes per shard file")
      .option("workers", std::to_string(default_workers()), "threads, each making whole shards")
      .option("precision", "float32", "float32 (D4RL's) or float64")
      .flag("gzip", "compress the HDF5 files")
      .flag("quiet", "no progress line");
  add_navigator_options(args);
  args.option("format", "d4rl", "antmaze_data in D4RL's layout (antmaze_data.h5) or minari (the folder antmaze_data, Minari's layout)",
              "d4rl|minari");
  if (!args.parse(argv)) return 0;
  const MazeLayout layout = layout_option(args);
  AntMazeDataConfig c;
  c.episodes = args.integer("episodes");
  c.episodes_per_shard = args.integer("episodes-per-shard");
  c.seed = args.seed("seed");
  c.workers = static_cast<int>(args.integer("workers"));
  c.gzip = args.is_set("gzip");
  c.layout = write_options(args).layout;
  c.progress = !args.is_set("quiet");
  c.episode.rows = static_cast<int>(args.integer("rows"));
  c.episode.action_noise = args.number("noise");
  c.episode.precision = parse_precision(args.str("precision"));
  c.episode.navigator = navigator_config(args);
  const AntMazeDataSummary s = generate_antmaze_dataset(layout, args.str("out"), c);
  std::printf("%lld rows, %lld episodes on maze %s (%d shards made, %d kept) in %.1f s; %lld episodes reached "
              "their goal (mean %.1f steps), %lld with a fall\n",
              static_cast<long long>(s.rows), static_cast<long long>(s.episodes), layout.name().c_str(), s.shards_made,
              s.shards_kept, s.seconds, static_cast<long long>(s.reached), s.mean_steps_to_goal,
              static_cast<long long>(s.fell));
  return 0;
}

int demos_command(const Argv& argv) {
  Args args("fist antmaze demos --region left|right|bottom --out FILE [options]",
            "Generates demonstrations on the unblocked maze from random starts outside the region (cells free "
            "in the region's blocked layout) to the centre of the region's target cell.");
  args.required("region", "left, right or bottom").required("out", "output HDF5 file or Minari folder");
  add_layout_option(args, "large", "the maze the demos walk in");
  add_maze_demo_options(args, AntMazeDemoConfig().action_noise);
  add_navigator_options(args);
  add_format_option(args, "out");
  if (!args.parse(argv)) return 0;
  const MazeRegion& region = maze_region(args.str("region"));
  const MazeDemoFlags f = maze_demo_flags(args);
  AntMazeDemoConfig c;
  c.count = f.count;
  c.seed = f.seed;
  c.action_noise = f.noise;
  c.min_length = f.min_length;
  c.max_steps = f.max_steps;
  c.precision = f.precision;
  c.navigator = navigator_config(args);
  const Dataset demos =
      generate_antmaze_demos(layout_option(args), MazeLayout::builtin(region.blocked_layout), region.target, c);
  write_maze_dataset(args, demos, AntMaze::kActionLimit);
  std::printf("%d demos, %lld rows to cell (%d, %d) -> %s\n", c.count, static_cast<long long>(demos.size()),
              region.target.row, region.target.col, args.str("out").c_str());
  return 0;
}

}  // namespace

int antmaze_command(const Argv& argv) {
  return dispatch("fist antmaze",
                  {
                      {"controller", "measure the goal-reaching controller between random start-goal pairs",
                       controller_command},
                      {"data", "generate offline data (random starts and goals, noisy controller)", data_command},
                      {"demos", "generate demonstrations into a region's target", demos_command},
                  },
                  argv);
}

}  // namespace fist::cli
