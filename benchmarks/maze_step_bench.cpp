// fist_bench maze-step: PointMaze physics alone, and physics + oracle controller + data rows, in
// transitions per second on one core.
#include <chrono>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "benchmarks.h"
#include "fist/cli/args.h"
#include "fist/common/atomic_file.h"
#include "fist/tasks/pointmaze/maze_data.h"
#include "fist/tasks/pointmaze/point_maze.h"

namespace fist::bench {

int maze_step_benchmark(const cli::Argv& argv) {
  cli::Args args("fist_bench maze-step [--steps N] [--layout NAME] [--json FILE]",
                 "Measures PointMaze steps/s (physics only) and generator transitions/s (physics, noisy "
                 "oracle controller and dataset rows).");
  args.option("steps", "1000000", "steps per measurement")
      .option("layout", "left-blocked", "maze layout")
      .option("repeats", "3", "measurements; the best is reported")
      .option("json", "", "write results as JSON to this file");
  if (!args.parse(argv)) return 0;
  const int64_t steps = args.integer("steps");
  const int repeats = static_cast<int>(args.integer("repeats"));
  const auto layout = MazeLayout::resolve(args.str("layout"));
  using clock = std::chrono::steady_clock;

  double best_physics = 0, best_generator = 0;
  for (int r = 0; r < repeats; ++r) {
    PointMaze env(layout);
    env.reset(static_cast<uint64_t>(r));
    Rng rng(static_cast<uint64_t>(r));
    double action[2];
    const auto t0 = clock::now();
    for (int64_t t = 0; t < steps; ++t) {
      action[0] = rng.uniform(-1, 1);
      action[1] = rng.uniform(-1, 1);
      env.step(action);
    }
    const double physics = steps / std::chrono::duration<double>(clock::now() - t0).count();
    best_physics = std::max(best_physics, physics);

    MazeDataConfig c;
    c.transitions = steps;
    c.seed = static_cast<uint64_t>(r);
    const auto t1 = clock::now();
    const Dataset d = generate_maze_data(layout, c);
    const double generator = steps / std::chrono::duration<double>(clock::now() - t1).count();
    best_generator = std::max(best_generator, generator);
    std::printf("run %d: physics %.0f steps/s, generator %.0f transitions/s (%lld rows)\n", r, physics, generator,
                static_cast<long long>(d.size()));
  }
  std::printf("best: physics %.0f steps/s, generator %.0f transitions/s on layout %s\n", best_physics,
              best_generator, layout.name().c_str());
  if (!args.str("json").empty()) {
    nlohmann::json j = {{"benchmark", "maze-step"},       {"layout", layout.name()},
                        {"steps", steps},                 {"physics_steps_per_second", best_physics},
                        {"generator_transitions_per_second", best_generator}};
    write_text_atomically(args.str("json"), j.dump(2) + "\n");
  }
  return 0;
}

}  // namespace fist::bench
