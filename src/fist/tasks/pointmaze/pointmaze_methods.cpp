// The PointMaze-only methods: FIST with the waypoint-oracle look-ahead (the paper's FIST (oracle)
// ablation) and FIST with skills from far noisier offline data (the paper's limitation study).
#include <filesystem>

#include "fist/agents/target_fed_policy.h"
#include "fist/data/hdf5_io.h"
#include "fist/experiments/methods/methods.h"
#include "fist/experiments/task.h"
#include "fist/tasks/pointmaze/pointmaze_task.h"
#include "fist/tasks/pointmaze/waypoint_controller.h"
#include "fist/training/skill_trainer.h"

namespace fist {

Method fist_oracle_method(const PointMazeTaskConfig& task) {
  return {"fist-oracle", MethodOrigin::Paper, "FIST (oracle): the target is where the noiseless waypoint controller is H steps ahead",
          [task](MethodContext& c, int64_t max_batch) {
            FistPolicyOptions o;
            o.max_batch = max_batch;
            o.distance = LookupDistance::Euclidean;  // the look-up is unused; no distance model needed
            auto skills = make_skill_policy(c.finetuned_skills().model_path, "", c.demos(), o);
            const MazeCell t = find_region(task, c.variant()).target;
            auto oracle = std::make_shared<OracleLookahead>(task.maze);
            const WaypointController::Vec2 target{double(t.row), double(t.col)};
            const int horizon = static_cast<int>(o.horizon);
            return std::unique_ptr<BatchPolicy>(std::make_unique<TargetFedPolicy>(
                std::move(skills), [oracle, target, horizon](const double* observation, double* out) {
                  oracle->predict(observation, target, horizon, out);
                }));
          },
          {skill_pretraining_stage()}};
}

// Offline data recorded with N(0, 1.5^2) instead of N(0, 0.5^2) on the controller's action (the
// paper does not give its noise level). The contrastive distance is FIST's own; the skills are
// pretrained on the noisy data and fine-tuned on the demos.
Method fist_noisy_data_method(const PointMazeTaskConfig& task) {
  return {"fist-noisy-data", MethodOrigin::Paper, "FIST with skills pretrained on offline data with N(0, 1.5^2) action noise (3x)",
          [task](MethodContext& c, int64_t max_batch) {
            MazeDataConfig dc = pointmaze_data_config(c.budget(), c.base_seed());
            dc.action_noise = 1.5;
            const MazeLayout& blocked = find_region(task, c.variant()).data_layout;
            const std::string settings = maze_data_settings(blocked, dc);
            std::string path;
            c.stage("noisy offline data", {"data_noisy", settings, StageInput::None}, [&](const std::string& dir) {
              path = dir + "/data.h5";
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
            StageRecipe on_noisy{"skills_noisy", to_json(pre), StageInput::OwnData};
            on_noisy.own_data_key = settings;
            const TrainingResult p = c.stage("skill pretraining on the noisy data", on_noisy,
                                             [&](const std::string& dir) { return train_skills(noisy, pre, dir); });
            const SkillTrainingConfig tune = c.skill_finetune_config();
            const TrainingResult f = c.stage(
                "skill fine-tuning (noisy pretraining)",
                {"skills_noisy_finetuned", to_json(tune), StageInput::Demos, p.model_path},
                [&](const std::string& dir) { return train_skills(c.demos(), tune, dir, p.model_path); });
            PolicySpec s;  // FIST's settings, re-selecting every step
            s.skills = f.model_path;
            s.distance_model = c.finetuned_distance().model_path;
            return c.skill_policy(s, max_batch);
          },
          {distance_pretraining_stage()}};
}

}  // namespace fist
