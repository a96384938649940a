#pragma once
// Pretraining and fine-tuning of the FIST skill model (docs/design.md, Skill model and losses; Fine-tuning): windows from
// the offline data (or a few demos), the full loss L = rec + beta KL + prior term, RAdam or Adam,
// a JSONL log, periodic atomic checkpoints and bit-exact resume on one thread.
//
// A run lives in one output directory:
//   config.json   the resolved config (state/action dims from the data, steps resolved from epochs,
//                 and under "inputs" fingerprints of the data and the initial model), written first;
//   log.jsonl     one JSON object a line: training lines (step, every loss term, windows_per_second,
//                 lr, elapsed) every log_every steps, validation lines ("kind": "validation", val_*);
//   checkpoint.pt model + optimiser + both RNG states + step, every checkpoint_every steps and at the end;
//   model.pt      final weights with the model config (load_skill_model needs nothing else);
//   result.json   the TrainingResult.
// Calling again on the same directory with the same config returns the cached result (model.pt and
// result.json present) or resumes from checkpoint.pt as if never stopped; a different config.json is
// an error naming the directory. "threads" and "progress" are not compared.
#include <cstdint>
#include <functional>
#include <string>

#include "fist/data/dataset.h"
#include "fist/models/skill_model.h"
#include "fist/training/training_config.h"

namespace fist {

// Test and tooling hooks; the defaults do nothing.
struct TrainingHooks {
  // > 0: return after this step as a killed job would (no model.pt, no result.json, no checkpoint
  // beyond the periodic ones). The returned result has the steps done so far.
  int64_t stop_after_step = 0;
  // > 0: the "rec" term (distance: "infonce") of this step reads NaN, to exercise the NaN stop.
  int64_t nan_at_step = 0;
};

// Trains on `data` (episodes from split_episodes(data); for fine-tuning, the demos). `init_model`
// non-empty: start from that model.pt; its model config replaces config.model entirely (so the
// architecture, beta and prior loss are the pretrained model's), and config.finetune picks what
// trains: "all" every parameter, "inverse" only the inverse model and the state prior when present
// (the encoder and decoder are frozen in eval mode, so their BatchNorm statistics stay as they were;
// the loss is still the full loss). Validation (validation_fraction > 0) holds out episode pieces
// with split_for_validation and evaluates up to 8192 of their windows every validate_every steps
// and at the end, in eval mode without gradients and with a fixed noise seed; it does not disturb
// the training random streams. A NaN/Inf loss stops with a fist::Error naming the step and the term.
TrainingResult train_skills(const Dataset& data, const SkillTrainingConfig& config, const std::string& out_dir,
                            const std::string& init_model = "");
TrainingResult train_skills(const Dataset& data, const SkillTrainingConfig& config, const std::string& out_dir,
                            const std::string& init_model, const TrainingHooks& hooks);

// What a skill model.pt records beside the weights.
struct SkillModelInfo {
  SkillModelConfig model;
  int64_t horizon = 10;  // H of the windows it was trained on
  int64_t steps = 0;     // training steps behind it
};
SkillModelInfo read_skill_model_info(const std::string& model_path);

// Loads a model.pt written by train_skills: eval mode, ready for inference; `info`, when given,
// receives what the file records beside the weights (read from the same opening of the file).
SkillModel load_skill_model(const std::string& model_path, SkillModelInfo* info = nullptr);

}  // namespace fist
