#pragma once
// The optimisation loop every trainer shares once its run directory, model, optimiser and sampler
// exist: resume from checkpoint.pt, one caller-defined step at a time, log.jsonl lines every
// log_every steps, atomic checkpoints every checkpoint_every steps and at the end, the progress
// line, the non-finite-parameter check and the test hook that stops a run as a kill would.
#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "fist/common/rng.h"
#include "fist/training/checkpoint.h"
#include "fist/training/skill_trainer.h"  // TrainingHooks

namespace fist {

struct TrainingLoopSpec {
  std::string what;              // names the run in errors: "train distance (DIR)"
  std::string label;             // the progress line's label
  std::string unit = "windows";  // what a batch holds, for the progress line
  int64_t steps = 0, batch_size = 0, log_every = 50, checkpoint_every = 500;
  bool progress = true;
  int64_t stop_after_step = 0;   // TrainingHooks::stop_after_step
};

// One optimiser step: sample, forward, check the loss terms (check_finite_losses), backward,
// update; returns the step's logged values, in order.
using TrainingStep = std::function<std::vector<std::pair<std::string, double>>(int64_t step)>;

struct TrainingLoopOutcome {
  TrainingResult result;  // steps done, wall time, final metrics (model_path left empty)
  bool finished = false;  // false when stop_after_step ended the run early
};

// Runs the steps after the checkpoint (start == Resume) or from step 1 (Fresh) up to spec.steps.
// `rng` is the sampler's generator: it is checkpointed and restored with the model and optimiser.
TrainingLoopOutcome run_training_loop(const RunPaths& paths, RunStart start, const TrainingLoopSpec& spec,
                                      torch::nn::Module& model, torch::optim::Optimizer& optimizer, Rng& rng,
                                      const TrainingStep& step_fn);

}  // namespace fist
