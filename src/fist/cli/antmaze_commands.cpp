// `fist antmaze ...`: the AntMaze ant, its goal-reaching controller and its data.
#include <algorithm>
#include <cstdio>
#include <thread>

#include "fist/cli/args.h"
#include "fist/cli/commands.h"
#include "fist/common/atomic_file.h"
#include "fist/common/progress.h"
#include "fist/tasks/antmaze/ant_controller.h"

namespace fist::cli {
namespace {

int default_workers() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

int controller_command(const Argv& argv) {
  Args args("fist antmaze controller [--pairs N] [--noise SD] [options]",
            "Measures the goal-reaching controller (a trot steered along the maze's grid) between random "
            "start-goal pairs: success within the step cap, falls, steps and walking speed.");
  args.option("layout", "large", "maze layout: a built-in name or a layout file")
      .option("pairs", "200", "random start-goal pairs (start and goal in different free cells)")
      .option("seed", "1", "random seed (pair p draws from derive_seed(seed, p))")
      .option("noise", "0", "N(0, sd^2) added to every action element (the data uses 0.2)")
      .option("max-steps", "1000", "steps per pair (0.1 s each)")
      .option("workers", std::to_string(default_workers()), "threads, each running whole pairs")
      .option("json", "", "write the summary and every pair here (JSON)")
      .flag("list", "print every pair, not only the failed ones");
  if (!args.parse(argv)) return 0;
  const MazeLayout layout = MazeLayout::resolve(args.str("layout"));
  AntNavigatorTrialConfig c;
  c.pairs = static_cast<int>(args.integer("pairs"));
  c.seed = args.seed("seed");
  c.action_noise = args.number("noise");
  c.max_steps = static_cast<int>(args.integer("max-steps"));
  c.workers = static_cast<int>(args.integer("workers"));
  Progress progress("controller", c.pairs, "pairs");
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

}  // namespace

int antmaze_command(const Argv& argv) {
  return dispatch("fist antmaze",
                  {
                      {"controller", "measure the goal-reaching controller between random start-goal pairs",
                       controller_command},
                  },
                  argv);
}

}  // namespace fist::cli
