#pragma once
// Training of FIST's contrastive distance (appendix A.1; docs/design.md, Contrastive distance): InfoNCE over (s_t, s_t+k)
// pairs with the batch's other positives as negatives, Adam; then fine-tuning with a fraction of
// each batch drawn from the demos. Same run-directory contract as train_skills (skill_trainer.h):
// config.json, log.jsonl (step, infonce, top1, windows_per_second, lr, elapsed), checkpoint.pt,
// model.pt, result.json; cached reruns, bit-exact resume on one thread, NaN stop with the step.
#include <string>

#include "fist/data/dataset.h"
#include "fist/models/distance_model.h"
#include "fist/training/skill_trainer.h"  // TrainingHooks
#include "fist/training/training_config.h"

namespace fist {

// `demos` may be null (pretraining). With demos, round(demo_fraction * batch_size) pairs of every
// batch come from the demos' episodes and the rest from `data`. `init_model` non-empty: start from
// that model.pt (its model config replaces config.model). top1 (logged) is the fraction of anchors
// whose own positive scores highest in the batch.
TrainingResult train_distance(const Dataset& data, const Dataset* demos, const DistanceTrainingConfig& config,
                              const std::string& out_dir, const std::string& init_model = "");
TrainingResult train_distance(const Dataset& data, const Dataset* demos, const DistanceTrainingConfig& config,
                              const std::string& out_dir, const std::string& init_model, const TrainingHooks& hooks);

// Loads a model.pt written by train_distance, in eval mode.
DistanceModel load_distance_model(const std::string& model_path);
DistanceModelConfig read_distance_model_config(const std::string& model_path);

// Top-1 accuracy of InfoNCE on one batch: the fraction of rows whose own positive has the largest
// logit (no gradients).
double distance_top1(DistanceModel& model, const DistanceBatch& batch);

}  // namespace fist
