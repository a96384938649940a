// fist_bench kitchen-expert: the Kitchen data generator's rate on one core, split into the
// expert's share (IK and scripts) and the physics' (the environment step), on the expert's own
// episodes: contacts make these physics costlier than kitchen-step's free motion.
#include <chrono>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "benchmarks.h"
#include "fist/cli/args.h"
#include "fist/common/atomic_file.h"
#include "fist/tasks/kitchen/kitchen.h"
#include "fist/tasks/kitchen/kitchen_data.h"
#include "fist/tasks/kitchen/kitchen_expert.h"

namespace fist::bench {

int kitchen_expert_benchmark(const cli::Argv& argv) {
  cli::Args args("fist_bench kitchen-expert [--episodes N] [--task K] [--model-dir DIR] [--json FILE]",
                 "Times the scripted expert's action and the environment step, on the expert's episodes of a "
                 "paper task.");
  args.option("episodes", "3", "episodes (260 steps each)")
      .option("task", "1", "paper task 1-4")
      .option("model-dir", "", "the D4RL kitchen model folder (default: FIST_KITCHEN_MODEL_DIR)")
      .option("json", "", "write results as JSON to this file");
  if (!args.parse(argv)) return 0;
  using clock = std::chrono::steady_clock;
  const auto model = std::make_shared<const KitchenModel>(args.str("model-dir"));
  const auto& task = kitchen_paper_task(args.str("task"));
  Kitchen env(model);
  KitchenExpert expert(model);
  double act_s = 0, step_s = 0;
  int64_t steps = 0;
  double action[Kitchen::kRobotDofs];
  for (int e = 0; e < static_cast<int>(args.integer("episodes")); ++e) {
    env.reset(static_cast<uint64_t>(e));
    expert.begin(env, task.order, static_cast<uint64_t>(e));
    for (int t = 0; t < 260; ++t, ++steps) {
      const auto t0 = clock::now();
      expert.act(env, action);
      const auto t1 = clock::now();
      env.step(action);
      const auto t2 = clock::now();
      act_s += std::chrono::duration<double>(t1 - t0).count();
      step_s += std::chrono::duration<double>(t2 - t1).count();
    }
  }
  const double physics_rate = steps / step_s, overall_rate = steps / (act_s + step_s);
  std::printf("expert %.3f ms/step, environment step %.3f ms/step: %.1f rows/s against %.1f env steps/s for the "
              "physics alone (%.1f%%)\n",
              1e3 * act_s / steps, 1e3 * step_s / steps, overall_rate, physics_rate, 100.0 * overall_rate / physics_rate);
  if (!args.str("json").empty())
    write_text_atomically(args.str("json"), nlohmann::json{{"steps", steps},
                                                           {"expert_ms_per_step", 1e3 * act_s / steps},
                                                           {"env_ms_per_step", 1e3 * step_s / steps},
                                                           {"rows_per_second", overall_rate},
                                                           {"physics_steps_per_second", physics_rate}}
                                                    .dump(2) + "\n");
  return 0;
}

}  // namespace fist::bench
