#pragma once
// What every trainer shares: the run directory's config.json (the resolved config and what
// identifies its inputs), and the optimisation loop once model, optimiser and sampler exist:
// resume from checkpoint.pt, one caller-defined step at a time, log.jsonl lines every log_every
// steps, an optional validation pass, atomic checkpoints every checkpoint_every steps and at the
// end, the progress line, the non-finite-parameter check and the test hook that stops a run as a
// kill would.
#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fist/common/file_lock.h"
#include "fist/common/rng.h"
#include "fist/training/checkpoint.h"
#include "fist/training/loop_bookkeeping.h"
#include "fist/training/run_directory.h"
#include "fist/training/data_parallel.h"
#include "fist/training/skill_trainer.h"  // TrainingHooks

namespace fist {

// Writes config.json (unless the directory holds a run: then it must have the same settings) as
// `resolved_config_json` plus "inputs": the data's rows and fingerprint, the model a fine-tuning
// run starts from (`init_model`, empty when training from scratch) and its fingerprint, and the
// trainer's own `extra_inputs` entries. Returns how the run starts (prepare_run_directory). In a
// data-parallel run rank 0 prepares the directory (its config also records the world size) and the
// others then read it.
RunStart prepare_training_run(const RunPaths& paths, const std::string& resolved_config_json, const Dataset& data,
                              const std::string& init_model, const nlohmann::ordered_json& extra_inputs,
                              DataParallel* parallel = nullptr);

// Holds `out_dir`'s lock while a run trains there, so that processes asked for the same run (the
// seeds of `fist reproduce --jobs`, two commands at once) train it once: the others wait, then
// find it cached. In a data-parallel run rank 0 holds it for all ranks. Call before
// prepare_training_run and keep the result until the run ends. With `progress`, a line says when it
// waits.
std::unique_ptr<FileLock> lock_training_run(const std::string& out_dir, const DataParallel* parallel, bool progress);

using LoopValues = std::vector<std::pair<std::string, double>>;

struct TrainingLoopSpec {
  std::string what;              // names the run in errors: "train distance (DIR)"
  std::string label;             // the progress line's label
  std::string unit = "windows";  // what a batch holds, for the progress line
  int64_t steps = 0, batch_size = 0, log_every = 50, checkpoint_every = 500;
  bool progress = true;
  int64_t stop_after_step = 0;   // TrainingHooks::stop_after_step
  double grad_clip_norm = 0;     // > 0: the gradients' global norm is clipped to this before each step
  // > 0: the rate of step s (1-based) is set to cosine_lr x (1 + cos(pi (s - 1) / steps)) / 2 before
  // it, so that a resumed run continues the same schedule (0: the optimiser's own rate throughout).
  double cosine_lr = 0;
  // Optional held-out pass, every validate_every steps and at the end: its values are logged as a
  // {"kind": "validation"} line and kept as the run's last validation metrics.
  int64_t validate_every = 0;
  std::function<LoopValues()> validate;
  // Data-parallel training (null: one process): logged values and gradients are averaged over the
  // processes before the check and the update; rank 0 alone logs, checkpoints and shows progress.
  DataParallel* parallel = nullptr;
};

// The spec of a trainer's run from its config (steps, batch_size, log_every, checkpoint_every,
// progress: the fields every training config has) and the test hooks.
template <class TrainingConfig>
TrainingLoopSpec training_loop_spec(const TrainingConfig& config, std::string what, std::string label,
                                    const TrainingHooks& hooks) {
  TrainingLoopSpec spec;
  spec.what = std::move(what);
  spec.label = std::move(label);
  spec.steps = config.steps;
  spec.batch_size = config.batch_size;
  spec.log_every = config.log_every;
  spec.checkpoint_every = config.checkpoint_every;
  spec.progress = config.progress;
  spec.stop_after_step = hooks.stop_after_step;
  return spec;
}

// The end of one step: stops on a non-finite loss term (check_finite_losses), then backward and
// update of `trainable`. Returns `values` for the log.
LoopValues apply_step(LoopValues values, int64_t step, const TrainingLoopSpec& spec, const torch::Tensor& loss,
                      const std::vector<torch::Tensor>& trainable, torch::optim::Optimizer& optimizer);

// One optimiser step: sample, forward, check the loss terms (check_finite_losses), backward,
// update; returns the step's logged values, in order.
using TrainingStep = std::function<LoopValues(int64_t step)>;

struct TrainingLoopOutcome {
  TrainingResult result;  // steps done, wall time, final metrics (model_path left empty)
  bool finished = false;  // false when stop_after_step ended the run early
};

// A finished run: model.pt (kind, the model's config and the run's info, both JSON) and
// result.json, written by rank 0 of a data-parallel run (the others return once they exist).
// Returns the result with its model_path.
TrainingResult finish_training_run(const RunPaths& paths, TrainingResult result, const std::string& kind,
                                   const std::string& model_config_json, const std::string& info_json,
                                   torch::nn::Module& model, DataParallel* parallel = nullptr);

// Runs the steps after the checkpoint (start == Resume) or from step 1 (Fresh) up to spec.steps.
// `rng` is the sampler's generator: it is checkpointed and restored with the model and optimiser.
TrainingLoopOutcome run_training_loop(const RunPaths& paths, RunStart start, const TrainingLoopSpec& spec,
                                      torch::nn::Module& model, torch::optim::Optimizer& optimizer, Rng& rng,
                                      const TrainingStep& step_fn);

}  // namespace fist
