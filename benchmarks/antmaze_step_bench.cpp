// fist_bench antmaze-step: the AntMaze data generator (physics, controller, noise and dataset rows)
// in rows per second on one core, beside the bare physics of the same episodes (their recorded
// actions replayed from their first states) in the maze and in a one-cell maze (8 walls): the
// generator's share of the physics rate, and what the maze's walls cost.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "benchmarks.h"
#include "fist/cli/args.h"
#include "fist/common/atomic_file.h"
#include "fist/tasks/antmaze/ant_maze.h"
#include "fist/tasks/antmaze/antmaze_data.h"

namespace fist::bench {
namespace {

// Replays the data's actions from each episode's first state: the physics of the same episodes.
double replay_rate(const MazeLayout& layout, const Dataset& data) {
  AntMaze env(layout);
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  for (const auto& e : split_episodes(data)) {
    env.reset_to(data.observations.row(e.begin));
    for (int64_t t = e.begin; t < e.end; ++t) env.step(data.actions.row(t));
  }
  return data.size() / std::chrono::duration<double>(clock::now() - t0).count();
}

}  // namespace

int antmaze_step_benchmark(const cli::Argv& argv) {
  cli::Args args("fist_bench antmaze-step [--steps N] [--layout NAME] [--json FILE]",
                 "Measures the AntMaze data generator's rows/s (physics, controller, noise, rows) on one core beside "
                 "the bare physics of the same episodes, in the maze and in a one-cell maze.");
  args.option("steps", "20000", "rows per measurement (whole episodes of 1,001 rows; 0.1 s of simulated time each)")
      .option("layout", "large", "maze layout")
      .option("repeats", "3", "measurements; the best is reported")
      .option("json", "", "write results as JSON to this file");
  if (!args.parse(argv)) return 0;
  const int64_t steps = args.integer("steps");
  const int repeats = static_cast<int>(args.integer("repeats"));
  const MazeLayout layout = MazeLayout::resolve(args.str("layout"));
  // A one-cell maze (8 walls around the ant): against it, the cost of the full maze's walls.
  const MazeLayout open = MazeLayout::parse("###\\#O#\\###", "one-cell");
  const auto model = std::make_shared<const AntMazeModel>(layout);
  AntMazeEpisodeConfig episode;
  const int64_t episodes = std::max<int64_t>(1, steps / episode.rows);
  using clock = std::chrono::steady_clock;

  double best_maze = 0, best_open = 0, best_generator = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = clock::now();
    const Dataset d = generate_antmaze_episodes(model, 0, episodes, static_cast<uint64_t>(r), episode);
    const double generator = d.size() / std::chrono::duration<double>(clock::now() - t0).count();
    const double maze = replay_rate(layout, d);
    const double floor = replay_rate(open, d);
    best_maze = std::max(best_maze, maze);
    best_open = std::max(best_open, floor);
    best_generator = std::max(best_generator, generator);
    std::printf("run %d: generator %.0f rows/s; physics of the same episodes %.0f steps/s in the maze (generator "
                "%.2f of it), %.0f in a one-cell maze\n",
                r, generator, maze, generator / maze, floor);
    std::fflush(stdout);
  }
  std::printf("best: physics %.0f steps/s in maze %s, %.0f in a one-cell maze; generator %.0f rows/s = %.2f of the "
              "physics rate\n",
              best_maze, layout.name().c_str(), best_open, best_generator, best_generator / best_maze);
  if (!args.str("json").empty()) {
    const nlohmann::json j = {{"benchmark", "antmaze-step"},
                              {"layout", layout.name()},
                              {"steps", steps},
                              {"physics_steps_per_second", best_maze},
                              {"one_cell_maze_steps_per_second", best_open},
                              {"generator_rows_per_second", best_generator},
                              {"generator_share_of_physics", best_generator / best_maze}};
    write_text_atomically(args.str("json"), j.dump(2) + "\n");
  }
  return 0;
}

}  // namespace fist::bench
