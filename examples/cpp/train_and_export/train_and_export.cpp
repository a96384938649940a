// FIST end to end from C++ with fist::fist, at a tiny budget (seconds): PointMaze offline data and
// three demos of the Left task, the skill model pretrained on the data and fine-tuned on the demos,
// the contrastive distance, then the policy as one bundle (policy.safetensors) and two episodes of
// it in PointMaze recorded as episodes.csv, for the control_loop example to replay (and the spec as
// policy.json, which `fist evaluate pointmaze --policy` and `fist export policy --policy` read).
//
//   train_and_export OUT_DIR [STEPS]
#include <cstdio>
#include <cstdlib>
#include <string>

#include <fist/agents/build_policy.h>
#include <fist/common/atomic_file.h>
#include <fist/common/error.h>
#include <fist/common/rng.h>
#include <fist/data/hdf5_io.h>
#include <fist/envs/maze_layout.h>
#include <fist/models/torch_setup.h>
#include <fist/runtime/policy_bundle.h>
#include <fist/tasks/pointmaze/maze_data.h>
#include <fist/tasks/pointmaze/point_maze.h>
#include <fist/training/distance_trainer.h>
#include <fist/training/skill_trainer.h>

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s OUT_DIR [STEPS]\n", argv[0]);
    return 2;
  }
  const std::string out = argv[1];
  const int64_t steps = argc == 3 ? std::atoll(argv[2]) : 200;
  try {
    fist::set_torch_threads(1);
    // Offline data in the LARGE maze and three demos to the Left task's goal cell.
    const fist::MazeLayout layout = fist::MazeLayout::builtin("large");
    fist::MazeDataConfig data_config;
    data_config.transitions = 20000;
    const fist::Dataset data = fist::generate_maze_data(layout, data_config);
    fist::MazeDemoConfig demo_config;
    demo_config.count = 3;
    const fist::Dataset demos = fist::generate_maze_demos(layout, fist::maze_region("left").target, demo_config);
    fist::write_d4rl(out + "/demos.h5", demos);

    // Skills pretrained on the data, fine-tuned on the demos; the distance on both.
    fist::SkillTrainingConfig skills = fist::SkillTrainingConfig::maze_preset();
    skills.steps = steps;
    skills.batch_size = 128;
    skills.progress = false;
    fist::train_skills(data, skills, out + "/skills");
    fist::SkillTrainingConfig finetune = skills;
    finetune.steps = steps / 2;
    const fist::TrainingResult tuned = fist::train_skills(demos, finetune, out + "/finetuned", out + "/skills/model.pt");
    fist::DistanceTrainingConfig distance;
    distance.steps = steps;
    distance.batch_size = 128;
    distance.progress = false;
    const fist::TrainingResult dist = fist::train_distance(data, &demos, distance, out + "/distance");

    // FIST's policy as a spec, then as one bundle for the runtime.
    fist::PolicySpec spec;
    spec.skills = tuned.model_path;
    spec.distance_model = dist.model_path;
    spec.demos = out + "/demos.h5";
    fist::PolicyInputs inputs;
    inputs.demos = &demos;
    fist::write_policy_bundle(out + "/policy.safetensors", fist::policy_bundle(spec, inputs));
    fist::write_text_atomically(out + "/policy.json", fist::to_json(spec));  // for fist evaluate --policy

    // Two episodes in PointMaze with the policy built from the model files (libtorch), recorded.
    fist::BuiltPolicy built = fist::build_policy(spec, inputs);
    fist::PointMaze env(layout);
    std::string csv = "episode,seed,obs_0,obs_1,obs_2,obs_3,action_0,action_1\n";
    char cell[64];
    for (int episode = 0; episode < 2; ++episode) {
      const uint64_t seed = fist::derive_seed(0, static_cast<uint64_t>(episode));
      env.reset_to(demos.observations.at(0, 0) + 0.1 * episode, demos.observations.at(0, 1));
      built.policy->reset(0, seed);
      double obs[4], action[2];
      for (int t = 0; t < 150; ++t) {
        env.observation(obs);
        built.policy->act_batch(1, obs, action);
        csv += std::to_string(episode) + "," + std::to_string(seed);
        for (const double v : obs) std::snprintf(cell, sizeof cell, ",%.17g", v), csv += cell;
        for (const double v : action) std::snprintf(cell, sizeof cell, ",%.17g", v), csv += cell;
        csv += "\n";
        env.step(action);
      }
      std::printf("episode %d: %.2f from the goal after 150 steps\n", episode, env.distance_to_target());
    }
    fist::write_text_atomically(out + "/episodes.csv", csv);
    std::printf("wrote %s/policy.safetensors and %s/episodes.csv\n", out.c_str(), out.c_str());
    return 0;
  } catch (const fist::Error& e) {
    std::fprintf(stderr, "train_and_export: %s\n", e.what());
    return 1;
  }
}
