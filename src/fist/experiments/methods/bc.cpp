// The atomic-action baselines: BC+FT (paper section 4.1) and Goal-BC (appendix, the ablation of the
// inverse skill model), each pretrained on the offline data and fine-tuned on the demos with the
// skill model's budgets (pretraining steps at batch 1024; 50 epochs over the demos at batch 128).
#include "fist/agents/pooled_demos.h"
#include "fist/agents/action_agent.h"
#include "fist/agents/export_networks.h"
#include "fist/experiments/methods/methods.h"
#include "fist/training/action_policy_trainer.h"
#include "fist/training/distance_trainer.h"

namespace fist {
namespace {

ActionTrainingConfig action_pretraining_config(const MethodContext& c, bool goal_conditioned) {
  const SkillTrainingConfig skills = c.skill_finetune_config();
  ActionTrainingConfig pre;
  pre.model.goal_conditioned = goal_conditioned;
  pre.steps = c.skill_pretraining_config().steps;  // the skill pretraining budget; reading it trains nothing
  pre.seed = c.base_seed();
  pre.threads = skills.threads;
  pre.progress = skills.progress;
  pre.grad_clip_norm = c.skill_pretraining_config().grad_clip_norm;  // the task's, as for its skills
  return pre;
}

TrainingResult pretrain_action_policy(MethodContext& c, const std::string& kind, const ActionTrainingConfig& pre) {
  return c.stage(kind + " pretraining", {kind, to_json(pre), StageInput::Data},
                 [&](const std::string& dir) { return train_action_policy(c.data(), pre, dir); });
}

Method action_method(std::string name, std::string description, bool goal_conditioned) {
  const std::string kind = goal_conditioned ? "goal_bc" : "bc";
  std::vector<SharedStage> shared = {{kind + " pretraining", [goal_conditioned, kind](MethodContext& c) {
                                        pretrain_action_policy(c, kind, action_pretraining_config(c, goal_conditioned));
                                      }}};
  if (goal_conditioned) shared.push_back(distance_pretraining_stage());
  return {std::move(name), MethodOrigin::Paper, std::move(description), [goal_conditioned, kind](MethodContext& c, int64_t max_batch) {
            const SkillTrainingConfig skills = c.skill_finetune_config();
            const ActionTrainingConfig pre = action_pretraining_config(c, goal_conditioned);
            const TrainingResult p = pretrain_action_policy(c, kind, pre);
            ActionTrainingConfig tune = pre;
            tune.batch_size = skills.batch_size;
            tune.epochs = skills.epochs;
            tune.lr_schedule = skills.lr_schedule;
            tune.seed = c.seed();
            const TrainingResult f = c.stage(
                kind + " fine-tuning", {kind + "_finetuned", to_json(tune), StageInput::Demos, p.model_path},
                [&](const std::string& dir) { return train_action_policy(c.demos(), tune, dir, p.model_path); });
            auto policy = load_action_policy(f.model_path);
            std::unique_ptr<DemoLookup> lookup;
            if (goal_conditioned) {
              auto distance = load_distance_model(c.finetuned_distance().model_path);
              lookup = std::make_unique<DemoLookup>(pooled_demos(c.demos()), pre.horizon,
                                                    LookupDistance::Learned, export_distance_encoder(*distance),
                                                    max_batch);
            }
            // Actions are sampled from the Gaussian, as the authors' baselines act (docs/design.md).
            ActionAgentOptions act;
            act.sample = true;
            act.log_sigma_min = static_cast<float>(policy->config().log_sigma_min);
            act.log_sigma_max = static_cast<float>(policy->config().log_sigma_max);
            return std::unique_ptr<BatchPolicy>(std::make_unique<ActionAgent>(
                export_action_policy(*policy), c.demos().observation_dim(), c.demos().action_dim(), std::move(lookup),
                max_batch, act));
          },
          shared};
}

}  // namespace

Method bc_method() {
  return action_method("bc", "BC+FT: a Gaussian policy pi(a | s) trained on the data, fine-tuned on the demos", false);
}
Method goal_bc_method() {
  return action_method("goal-bc", "Goal-BC: q(a_t | s_t, s_t+H) on atomic actions, driven by FIST's look-up", true);
}

}  // namespace fist
