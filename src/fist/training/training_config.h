#pragma once
// Settings of the two trainers (skill model, contrastive distance), the result they return, and
// their JSON form: the same text is read from config files (`fist train ... --config FILE.json`) and
// written as config.json beside every checkpoint. Partial files are fine (missing keys keep the
// base's value); an unknown key, a value of the wrong type or an unknown enum name is a fist::Error
// naming the file and the key.
//
// Included through skill_trainer.h / distance_trainer.h; it pulls in torch through the model
// configs, so non-torch code should include it only where it needs the trainers.
#include <cstdint>
#include <map>
#include <string>

#include "fist/models/distance_model.h"
#include "fist/models/skill_model.h"
#include "fist/training/window_sampler.h"

namespace fist {

struct SkillTrainingConfig {
  SkillModelConfig model;            // state_dim/action_dim are taken from the data at train time
  int64_t horizon = 10;
  WindowSampling sampling = WindowSampling::UniformWindow;
  int64_t batch_size = 1024;
  int64_t steps = 10000;             // optimiser steps (also settable as epochs: see below)
  double epochs = 0;                 // if > 0, steps = ceil(epochs * windows / batch_size)
  std::string optimizer = "radam";   // "radam" | "adam"
  double learning_rate = 1e-3;
  // "constant" | "cosine": the rate falls from learning_rate to 0 along a half cosine over the
  // run's steps, so that the last weights are not wherever the last full-rate step left them.
  std::string lr_schedule = "constant";
  uint64_t seed = 0;
  double validation_fraction = 0.0;  // 0: no validation split
  int64_t validate_every = 500, checkpoint_every = 500, log_every = 50;
  int threads = 1;
  std::string finetune = "all";      // when fine-tuning from a checkpoint: "all" | "inverse" (only q_psi trains)
  // > 0: the gradients' global norm is clipped to this before every step (0: never, the authors'
  // form). Keeps the first RAdam steps (plain momentum steps before its rectification starts)
  // from blowing up the prior NLLs on data with large coordinates (AntMaze).
  double grad_clip_norm = 0;
  // true: every BatchNorm layer normalises with its running statistics and leaves them as they
  // are (its scale and shift still train). For fine-tuning: the pretrained statistics stay those
  // of the data the skills were learned on, instead of drifting to a 10-demo batch's.
  bool freeze_norm_statistics = false;
  bool progress = true;

  // The authors' PointMaze settings (maze model, batch 1024, uniform windows) and Kitchen settings
  // (kitchen model, batch 128, uniform episode then window).
  static SkillTrainingConfig maze_preset();
  static SkillTrainingConfig kitchen_preset();
  static SkillTrainingConfig preset(const std::string& name);  // "maze" | "kitchen"
  // Throws fist::Error naming the first setting out of range (model dims are checked at train time).
  void validate() const;
};

struct DistanceTrainingConfig {
  DistanceModelConfig model;          // state_dim from data
  int64_t horizon = 10;
  PositiveOffset offset = PositiveOffset::Horizon;
  int64_t batch_size = 1024;
  int64_t steps = 5000;
  double learning_rate = 1e-3;        // Adam
  uint64_t seed = 0;
  double demo_fraction = 0.5;         // when demos are given: this fraction of each batch are demo pairs (docs/design.md, Contrastive distance)
  int64_t checkpoint_every = 500, log_every = 50;
  int threads = 1;
  bool progress = true;

  void validate() const;
};

struct TrainingResult {
  int64_t steps = 0;
  double wall_seconds = 0;   // training time summed over every session of the run (resumes included)
  bool from_cache = false;
  // The last logged training metrics (means over the last log interval: rec, kl, inverse_prior,
  // total, ... or infonce, top1), plus the last validation ones prefixed "val_".
  std::map<std::string, double> final_metrics;
  std::string model_path;    // <out_dir>/model.pt
  int rank = 0, world_size = 1;  // of a data-parallel run (not written to result.json)
};

// JSON text (pretty-printed, keys in declaration order). Enums are written by name: sampling
// "window" | "episode", model.prior_loss "detached_nll" | "analytic_kl", offset "horizon" | "uniform".
std::string to_json(const SkillModelConfig& config);
std::string to_json(const DistanceModelConfig& config);
std::string to_json(const SkillTrainingConfig& config);
std::string to_json(const DistanceTrainingConfig& config);
std::string to_json(const TrainingResult& result);

// Parses `text`; keys not in it keep the value of `base` (the defaults, unless given). `source`
// names the text in errors (a file name). A top-level "inputs" object (what config.json records
// about the data and the initial model) is accepted and ignored.
SkillTrainingConfig skill_training_config_from_json(const std::string& text, const std::string& source);
SkillTrainingConfig skill_training_config_from_json(const std::string& text, const std::string& source,
                                                    const SkillTrainingConfig& base);
DistanceTrainingConfig distance_training_config_from_json(const std::string& text, const std::string& source);
DistanceTrainingConfig distance_training_config_from_json(const std::string& text, const std::string& source,
                                                          const DistanceTrainingConfig& base);
SkillModelConfig skill_model_config_from_json(const std::string& text, const std::string& source);
DistanceModelConfig distance_model_config_from_json(const std::string& text, const std::string& source);
TrainingResult training_result_from_json(const std::string& text, const std::string& source);

}  // namespace fist
