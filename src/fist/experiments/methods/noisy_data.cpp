// The paper's limitation study (Table "extremely noisy dataset"): FIST whose skills are extracted
// from offline data recorded with far noisier actions than the expert data, N(0, 1.5^2) instead of
// N(0, 0.5^2) on the controller's action (the paper does not give its noise level). The contrastive
// distance is FIST's own; the skills are pretrained on the noisy data and fine-tuned on the demos.
#include <filesystem>

#include <nlohmann/json.hpp>

#include "fist/data/hdf5_io.h"
#include "fist/envs/maze_data.h"
#include "fist/experiments/methods/methods.h"
#include "fist/experiments/pointmaze_reproduction.h"
#include "fist/training/skill_trainer.h"

namespace fist {

PointMazeMethod fist_noisy_data_method() {
  return {"fist-noisy-data", "FIST with skills pretrained on offline data with N(0, 1.5^2) action noise (3x)",
          [](PointMazeMethodContext& c, int64_t max_batch) {
            const PointMazeReproductionOptions& o = c.options();
            MazeDataConfig dc;
            dc.transitions = o.budget.transitions;
            dc.seed = o.seed;
            dc.action_noise = 1.5;
            const MazeLayout blocked = MazeLayout::builtin(maze_region(o.region).blocked_layout);
            const nlohmann::json settings = {{"layout", blocked.name()}, {"transitions", dc.transitions},
                                             {"seed", dc.seed}, {"action_noise", dc.action_noise}};
            const std::string dir = c.stage_dir("data_noisy", settings.dump());
            const std::string path = dir + "/data.h5";
            c.stage("noisy offline data", [&] {
              TrainingResult r;
              r.from_cache = std::filesystem::exists(path);  // written atomically: present means complete
              if (!r.from_cache) {
                std::filesystem::create_directories(dir);
                write_d4rl(path, generate_maze_data(blocked, dc));
              }
              return r;
            });
            const Dataset noisy = read_dataset(path);
            const SkillTrainingConfig pre = c.skill_pretraining_config();
            const TrainingResult p = c.stage("skill pretraining on the noisy data", [&] {
              return train_skills(noisy, pre, c.stage_dir("skills_noisy", to_json(pre), path));
            });
            const SkillTrainingConfig tune = c.skill_finetune_config();
            const TrainingResult f = c.stage("skill fine-tuning (noisy pretraining)", [&] {
              return train_skills(c.demos(), tune, c.stage_dir("skills_noisy_finetuned", to_json(tune), p.model_path),
                                  p.model_path);
            });
            FistPolicyOptions po;
            po.max_batch = max_batch;
            return std::unique_ptr<BatchPolicy>(
                make_skill_policy(f.model_path, c.finetuned_distance().model_path, c.demos(), po));
          }};
}

}  // namespace fist
