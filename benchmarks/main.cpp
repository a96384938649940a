// fist_bench: the benchmark commands (see benchmarks.h).
#include <cstdio>
#include <exception>

#include "benchmarks.h"
#include "fist/common/error.h"

int main(int argc, char** argv) {
  using fist::cli::Subcommand;
  const std::vector<Subcommand> table = {
      {"maze-step", "PointMaze physics + oracle controller steps per second", fist::bench::maze_step_benchmark},
      {"control-step", "FIST control step latency (batch 1) and batched rate", fist::bench::control_step_benchmark},
      {"train", "Skill-model training windows per second (PointMaze / Kitchen shapes)", fist::bench::train_benchmark},
      {"kitchen-step", "Kitchen environment steps per second beside the bare mj_step rate", fist::bench::kitchen_step_benchmark},
      {"kitchen-expert", "the Kitchen expert's share of the data generator's time", fist::bench::kitchen_expert_benchmark},
      {"policy-bundle", "a trained policy from its model files and from its bundle: load, size, step latency", fist::bench::policy_bundle_benchmark},
      {"antmaze-step", "AntMaze physics steps/s (maze and one-cell maze) and the data generator's rows/s", fist::bench::antmaze_step_benchmark},
  };
  try {
    return fist::cli::dispatch("fist_bench", table, fist::cli::Argv(argv + 1, argv + argc));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fist_bench: error: %s\n", e.what());
    return 1;
  }
}
