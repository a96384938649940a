#pragma once
// The MethodContext of one variant's reproduction: the offline data and demos, and the shared
// stages (pretrained and fine-tuned skills and distance), each trained on first use and cached on
// disk by its settings; every skill policy built through it is recorded for policy.json.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>

#include "fist/agents/build_policy.h"
#include "fist/experiments/reproduction.h"
#include "fist/experiments/stage_cache.h"
#include "fist/training/distance_trainer.h"
#include "fist/training/skill_trainer.h"

namespace fist {

// Runs a named stage (`run` says whether it was cached), timing it for the results.
using TimedStage = std::function<bool(const std::string&, const std::function<bool()>&)>;

// The shared stages of one variant, trained on first use.
class VariantContext final : public MethodContext {
 public:
  // `data` and `demos` as read from `data_path` and `demos_path`.
  VariantContext(const Task& task, const ReproductionOptions& o, const std::string& dir, const Dataset& data,
                 const Dataset& demos, std::string data_path, std::string demos_path, std::string data_key,
                 std::string demos_key, TimedStage timed_stage)
      : task_(task), o_(o), dir_(dir), data_(data), demos_(demos), data_path_(std::move(data_path)),
        demos_path_(std::move(demos_path)), data_key_(std::move(data_key)), demos_key_(std::move(demos_key)),
        timed_(std::move(timed_stage)) {
    skills_ = task.skill_pretraining(o.budget);
    skills_.seed = o.seed;
    skills_.threads = o.threads;
    skills_.progress = o.progress;
    distance_ = task.distance_pretraining(o.budget);
    distance_.seed = o.seed;
    distance_.threads = o.threads;
    distance_.progress = o.progress;
  }

  void set_seed(uint64_t seed) {
    if (seed != seed_) ft_.reset(), dft_.reset();
    seed_ = seed;
  }

  const Task& task() const override { return task_; }
  const std::string& variant() const override { return o_.variant; }
  const Budget& budget() const override { return o_.budget; }
  const Dataset& data() const override { return data_; }
  const Dataset& demos() const override { return demos_; }
  uint64_t base_seed() const override { return o_.seed; }
  uint64_t seed() const override { return seed_; }

  SkillTrainingConfig skill_pretraining_config() const override { return skills_; }
  SkillTrainingConfig skill_finetune_config() const override {
    SkillTrainingConfig tune = skills_;
    tune.batch_size = 128;
    tune.steps = 0;
    tune.epochs = o_.budget.finetune_epochs;
    tune.lr_schedule = o_.budget.finetune_lr_schedule;
    tune.finetune = o_.finetune;
    tune.seed = seed_;
    return tune;
  }
  DistanceTrainingConfig distance_finetune_config() const override {
    DistanceTrainingConfig tune = distance_;
    tune.steps = o_.budget.distance_finetune_steps;
    tune.seed = seed_;
    return tune;
  }

  const TrainingResult& pretrained_skills() override {
    if (!pre_)
      pre_ = stage("skill pretraining", {"skills", to_json(skills_), StageInput::Data},
                   [&](const std::string& dir) { return train_skills(data_, skills_, dir); });
    return *pre_;
  }
  const TrainingResult& finetuned_skills() override {
    if (!ft_) {
      const std::string init = pretrained_skills().model_path;
      const SkillTrainingConfig tune = skill_finetune_config();
      ft_ = stage("skill fine-tuning", {"skills_finetuned", to_json(tune), StageInput::Demos, init},
                  [&](const std::string& dir) { return train_skills(demos_, tune, dir, init); });
    }
    return *ft_;
  }
  const TrainingResult& pretrained_distance() override {
    if (!dpre_)
      dpre_ = stage("distance pretraining", {"distance", to_json(distance_), StageInput::Data},
                    [&](const std::string& dir) { return train_distance(data_, nullptr, distance_, dir); });
    return *dpre_;
  }
  const TrainingResult& finetuned_distance() override {
    if (!dft_) {
      const std::string init = pretrained_distance().model_path;
      const DistanceTrainingConfig tune = distance_finetune_config();
      dft_ = stage("distance fine-tuning", {"distance_finetuned", to_json(tune), StageInput::DataAndDemos, init},
                   [&](const std::string& dir) { return train_distance(data_, &demos_, tune, dir, init); });
    }
    return *dft_;
  }

  std::unique_ptr<BatchPolicy> skill_policy(PolicySpec spec, int64_t max_batch) override {
    spec.demos = demos_path_;
    if (spec.plan) spec.plan->data = data_path_;
    PolicyInputs in;
    in.demos = &demos_;
    in.plan_data = &data_;
    in.max_batch = max_batch;
    in.seed = seed_;
    BuiltPolicy built = build_policy(spec, in);
    // Its files by absolute path, so that `fist evaluate --policy` finds them from any folder.
    const auto absolute = [](std::string& path) {
      if (!path.empty()) path = std::filesystem::absolute(path).lexically_normal().string();
    };
    PolicySpec& r = built.spec;
    for (std::string* path : {&r.skills, &r.distance_model, &r.demos}) absolute(*path);
    if (r.plan) absolute(r.plan->data), absolute(r.plan->skills);
    recorded_policy_ = r;
    return std::move(built.policy);
  }
  // The spec of the last skill policy built, taken (none for a method that builds another policy).
  std::optional<PolicySpec> take_recorded_policy() {
    std::optional<PolicySpec> spec;
    spec.swap(recorded_policy_);
    return spec;
  }

  TrainingResult stage(const std::string& name, const StageRecipe& recipe,
                       const std::function<TrainingResult(const std::string& dir)>& train) override {
    const std::string dir = stage_dir(recipe);
    TrainingResult r;
    timed_(name, [&] { return (r = train(dir)).from_cache; });
    return r;
  }

 private:
  // The one place a stage's directory is named: <work dir>/<kind>-<hash of its settings and parent key>.
  std::string stage_dir(StageRecipe recipe) const {
    // A start model inside this variant's directory (a stage's model) keys by its path relative to
    // it: stage directories are named by content, so a copied or moved work directory keeps its cache.
    const std::string prefix = dir_ + "/";
    if (recipe.start_model.compare(0, prefix.size(), prefix) == 0) recipe.start_model.erase(0, prefix.size());
    return keyed_dir(dir_ + "/" + recipe.kind, recipe.settings, stage_parent_key(recipe, data_key_, demos_key_));
  }

  const Task& task_;
  const ReproductionOptions& o_;
  std::string dir_;
  const Dataset& data_;
  const Dataset& demos_;
  std::string data_path_, demos_path_;
  std::string data_key_, demos_key_;
  TimedStage timed_;
  SkillTrainingConfig skills_;
  DistanceTrainingConfig distance_;
  uint64_t seed_ = 0;
  std::optional<TrainingResult> pre_, ft_, dpre_, dft_;
  std::optional<PolicySpec> recorded_policy_;
};

}  // namespace fist
