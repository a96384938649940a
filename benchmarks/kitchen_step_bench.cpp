// fist_bench kitchen-step: Kitchen environment steps per second on one core, beside the bare
// mj_step rate of the same model (40 mj_steps make one environment step), so the ratio is the
// share of time the physics gets.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <mujoco/mujoco.h>
#include <nlohmann/json.hpp>

#include "benchmarks.h"
#include "fist/cli/args.h"
#include "fist/common/atomic_file.h"
#include "fist/tasks/kitchen/kitchen.h"

namespace fist::bench {

int kitchen_step_benchmark(const cli::Argv& argv) {
  cli::Args args("fist_bench kitchen-step [--steps N] [--model-dir DIR] [--json FILE]",
                 "Measures Kitchen environment steps/s and the bare mj_step rate of the same model / 40.");
  args.option("steps", "560", "environment steps per measurement (episodes of 280, random actions)")
      .option("model-dir", "", "the D4RL kitchen model folder (default: FIST_KITCHEN_MODEL_DIR)")
      .option("repeats", "3", "measurements; the best of each is reported")
      .option("json", "", "write results as JSON to this file");
  if (!args.parse(argv)) return 0;
  const int64_t steps = args.integer("steps");
  const int repeats = static_cast<int>(args.integer("repeats"));
  using clock = std::chrono::steady_clock;

  const auto t_load = clock::now();
  const auto model = std::make_shared<const KitchenModel>(args.str("model-dir"));
  const double load_s = std::chrono::duration<double>(clock::now() - t_load).count();
  const mjModel* m = model->model();
  const int S = Kitchen::kSubsteps;
  constexpr int kEpisode = 280;

  double best_env = 0, best_bare = 0;
  bool same_trajectory = true;
  std::vector<double> targets(static_cast<size_t>(steps) * 9);
  for (int r = 0; r < repeats; ++r) {
    // The environment, random actions, reset every episode; its position targets are kept.
    Kitchen env(model);
    Rng rng(static_cast<uint64_t>(r));
    double action[9];
    const auto t0 = clock::now();
    for (int64_t t = 0; t < steps; ++t) {
      if (t % kEpisode == 0) env.reset(static_cast<uint64_t>(t));
      for (double& a : action) a = rng.uniform(-1, 1);
      env.step(action);
      std::copy(env.position_target(), env.position_target() + 9, targets.begin() + 9 * t);
    }
    const double env_rate = steps / std::chrono::duration<double>(clock::now() - t0).count();

    // Bare MuJoCo on the same model along the same trajectory: the same resets and servo
    // targets, 40 mj_steps each, so both loops do identical physics.
    mjData* d = mj_makeData(m);
    const auto t1 = clock::now();
    for (int64_t t = 0; t < steps; ++t) {
      if (t % kEpisode == 0) {
        mj_resetData(m, d);
        std::copy(Kitchen::kInitQpos.begin(), Kitchen::kInitQpos.end(), d->qpos);
        mj_forward(m, d);
      }
      std::copy(targets.begin() + 9 * t, targets.begin() + 9 * (t + 1), d->ctrl);
      for (int s = 0; s < S; ++s) mj_step(m, d);
    }
    const double mj_rate = steps * S / std::chrono::duration<double>(clock::now() - t1).count();
    same_trajectory = same_trajectory && std::equal(d->qpos, d->qpos + m->nq, env.qpos());
    mj_deleteData(d);

    best_env = std::max(best_env, env_rate);
    best_bare = std::max(best_bare, mj_rate / S);
    std::printf("run %d: env %.1f steps/s, bare mj_step %.0f/s = %.1f env-step equivalents/s (ratio %.1f%%)\n", r,
                env_rate, mj_rate, mj_rate / S, 100.0 * env_rate * S / mj_rate);
  }
  std::printf("best: env %.1f steps/s, bare %.1f (mj_steps/s)/40, ratio %.1f%% (model compiled in %.2f s; "
              "same trajectory: %s)\n",
              best_env, best_bare, 100.0 * best_env / best_bare, load_s, same_trajectory ? "yes" : "NO");
  if (!args.str("json").empty()) {
    nlohmann::json j = {{"benchmark", "kitchen-step"},
                        {"steps", steps},
                        {"env_steps_per_second", best_env},
                        {"bare_mj_steps_per_second_over_40", best_bare},
                        {"ratio", best_env / best_bare},
                        {"model_compile_seconds", load_s},
                        {"same_trajectory", same_trajectory}};
    write_text_atomically(args.str("json"), j.dump(2) + "\n");
  }
  return 0;
}

}  // namespace fist::bench
