#pragma once
// The methods that `fist reproduce <task> --methods ...` compares (paper Table 4, section 4.3,
// appendix C): FIST, its ablations, SPiRL, BC+FT and Goal-BC. A method turns the shared stages of
// a variant (offline data, demos, pretrained and fine-tuned models, each trained once and cached on
// disk by its settings) into a policy for the evaluation runner, training whatever only it needs.
//
// Adding a method every task has: one file under experiments/methods/ defining a Method, and one
// line in experiments/methods/registry.cpp. A task's own methods come from Task::task_methods().
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fist/runtime/batch_policy.h"
#include "fist/agents/policy_spec.h"
#include "fist/data/dataset.h"
#include "fist/experiments/stage_recipe.h"
#include "fist/training/training_config.h"

namespace fist {

class Task;
struct Budget;

// What a method may use. The shared models are trained on first use and cached (on disk by the
// hash of their settings, in memory for the run), so methods that share a stage share its cost.
class MethodContext {
 public:
  virtual ~MethodContext() = default;
  virtual const Task& task() const = 0;
  virtual const std::string& variant() const = 0;
  virtual const Budget& budget() const = 0;
  virtual const Dataset& data() const = 0;   // the offline data
  virtual const Dataset& demos() const = 0;  // the demos
  virtual uint64_t base_seed() const = 0;    // the seed of the shared stages (data, demos, pretraining)
  virtual uint64_t seed() const = 0;         // this run's seed (fine-tuning, method training)
  // Skill model pretrained on the data (FIST's inverse model and SPiRL's prior beside each other),
  // and the same fine-tuned on the demos with this seed.
  virtual const TrainingResult& pretrained_skills() = 0;
  virtual const TrainingResult& finetuned_skills() = 0;
  // The contrastive distance pretrained on the data, and fine-tuned with demo pairs.
  virtual const TrainingResult& pretrained_distance() = 0;
  virtual const TrainingResult& finetuned_distance() = 0;
  // The settings of the shared stages, for methods that train otherwise. Reading them trains nothing.
  virtual SkillTrainingConfig skill_pretraining_config() const = 0;
  virtual SkillTrainingConfig skill_finetune_config() const = 0;
  virtual DistanceTrainingConfig distance_finetune_config() const = 0;
  // The skill policy `spec` describes (agents/build_policy.h) over this context's demos, with its
  // offline data for a plan (spec.demos and spec.plan->data are set to their files), serving up to
  // `max_batch` episodes. The spec as built is recorded as this seed's policy.json, which
  // `fist evaluate <task> --policy` rebuilds.
  virtual std::unique_ptr<BatchPolicy> skill_policy(PolicySpec spec, int64_t max_batch) = 0;
  // A stage of the method's own, trained (timed, with a progress header) unless its result is
  // cached: `train` trains it into `dir`, the directory its recipe's key names (stage_recipe.h).
  virtual TrainingResult stage(const std::string& name, const StageRecipe& recipe,
                               const std::function<TrainingResult(const std::string& dir)>& train) = 0;
};

// A stage every seed of a method shares (trained once, on the base seed), named so that the methods
// sharing it list it once. `train` trains it, or reads it from the cache, and makes no policy.
struct SharedStage {
  std::string name;
  std::function<void(MethodContext& context)> train;
};
SharedStage skill_pretraining_stage();     // MethodContext::pretrained_skills
SharedStage distance_pretraining_stage();  // MethodContext::pretrained_distance

// Where a method comes from: the paper's experiments (its tables and ablations), a configuration
// of the authors' released code that the paper does not describe, or this project's research.
enum class MethodOrigin { Paper, Authors, BeyondThePaper };
// "paper", "authors", "beyond-the-paper": as result.json records it.
const char* origin_name(MethodOrigin origin);
// "the paper's", "the authors' code", "beyond the paper": as --help and results pages group them.
const char* origin_label(MethodOrigin origin);
// The origin named `name` (origin_name's); throws fist::Error naming `where` otherwise.
MethodOrigin origin_named(const std::string& name, const std::string& where);

struct Method {
  std::string name;
  MethodOrigin origin;
  // One line, for --help and the results page; a beyond-the-paper method's says so.
  std::string description;
  // A policy serving up to `max_batch` episodes at once.
  std::function<std::unique_ptr<BatchPolicy>(MethodContext& context, int64_t max_batch)> make;
  // The shared stages `make` trains on first use. With seeds in several processes each process
  // trains them before its methods, each starting at a different one, so that two processes train
  // two stages at once where one would wait for the other's. Listing none only loses that overlap.
  std::vector<SharedStage> shared_stages = {};
};

// The methods every task has, in the results page's order.
const std::vector<Method>& generic_methods();

}  // namespace fist
