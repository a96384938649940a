#pragma once
// `fist_bench <name> [options]`: speed measurements, one file per benchmark, one line each in
// main.cpp's table. Each prints a human-readable line and, with --json FILE, machine-readable results.
#include "fist/cli/commands.h"

namespace fist::bench {

int maze_step_benchmark(const cli::Argv& argv);
int control_step_benchmark(const cli::Argv& argv);
int train_benchmark(const cli::Argv& argv);
int kitchen_step_benchmark(const cli::Argv& argv);
int kitchen_expert_benchmark(const cli::Argv& argv);
int antmaze_step_benchmark(const cli::Argv& argv);
int policy_bundle_benchmark(const cli::Argv& argv);

}  // namespace fist::bench
