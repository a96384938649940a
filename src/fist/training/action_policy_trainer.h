#pragma once
// Training of the atomic-action baselines (BC+FT's pi(a | s), Goal-BC's q(a_t | s_t, s_t+H)) by
// maximum likelihood on (s_t, a_t, s_t+H) taken from windows of the data (window_sampler.h), RAdam
// as the skill model. Same run-directory contract as train_skills: config.json, log.jsonl (step,
// nll, windows_per_second, lr, elapsed), checkpoint.pt, model.pt, result.json; cached reruns and
// bit-exact resume on one thread.
#include <cstdint>
#include <string>

#include "fist/data/dataset.h"
#include "fist/models/action_policy.h"
#include "fist/training/skill_trainer.h"  // TrainingHooks, TrainingResult

namespace fist {

struct ActionTrainingConfig {
  ActionPolicyConfig model;  // state/action dims come from the data
  int64_t horizon = 10;      // the goal is the state H steps after s_t (Goal-BC)
  int64_t batch_size = 1024;
  int64_t steps = 5000;
  double epochs = 0;         // if > 0, steps = ceil(epochs * windows / batch_size)
  double learning_rate = 1e-3;
  std::string lr_schedule = "constant";  // "constant" | "cosine" (SkillTrainingConfig's)
  uint64_t seed = 0;
  int64_t checkpoint_every = 500, log_every = 50;
  int threads = 1;
  double grad_clip_norm = 0;  // > 0: the gradients' global norm is clipped to this (SkillTrainingConfig's)
  bool progress = true;
  void validate() const;
};
std::string to_json(const ActionTrainingConfig& config);

// `init_model` non-empty: fine-tune from that model.pt (its model config replaces config.model).
TrainingResult train_action_policy(const Dataset& data, const ActionTrainingConfig& config,
                                   const std::string& out_dir, const std::string& init_model = "",
                                   const TrainingHooks& hooks = {});

// Loads a model.pt written by train_action_policy, in eval mode.
ActionPolicy load_action_policy(const std::string& model_path);

}  // namespace fist
