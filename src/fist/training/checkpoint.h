#pragma once
// Training checkpoints that resume bit-exactly: model, optimiser, the fist::Rng of the samplers
// and torch's CPU generator, written atomically. (Model files: models/model_file.h; the run
// directory: run_directory.h; the loop's bookkeeping: loop_bookkeeping.h.)
#include <torch/torch.h>

#include <cstdint>
#include <string>

#include "fist/common/rng.h"

namespace fist {

// ---- torch's default CPU generator (reparameterised samples, initialisation) ----
torch::Tensor torch_cpu_rng_state();
void set_torch_cpu_rng_state(const torch::Tensor& state);

// Restores torch's CPU generator state when it goes out of scope: work done inside (validation
// passes) then leaves the training stream of random numbers untouched.
class TorchRngGuard {
 public:
  TorchRngGuard() : state_(torch_cpu_rng_state()) {}
  ~TorchRngGuard() { set_torch_cpu_rng_state(state_); }
  TorchRngGuard(const TorchRngGuard&) = delete;
  TorchRngGuard& operator=(const TorchRngGuard&) = delete;

 private:
  torch::Tensor state_;
};

// ---- checkpoints ----

// Everything besides the model and optimiser that a resumed run needs.
struct TrainerState {
  int64_t step = 0;                 // optimiser steps completed
  Rng::State rng{};                 // the sampler's generator
  torch::Tensor torch_rng;          // torch's CPU generator (save: taken when empty; load: filled)
  std::string extra_json = "{}";    // trainer bookkeeping (metric accumulators, elapsed time, ...)
};

// Writes model (parameters and buffers), optimiser state and `state` to `path` atomically.
void save_checkpoint(const std::string& path, const torch::nn::Module& model,
                     const torch::optim::Optimizer& optimizer, TrainerState state);
// Loads what save_checkpoint wrote into `model` and `optimizer` (which must have the same shapes)
// and returns the rest; it does not touch torch's generator: call set_torch_cpu_rng_state.
// Throws fist::Error naming the file when it cannot be read.
TrainerState load_checkpoint(const std::string& path, torch::nn::Module& model, torch::optim::Optimizer& optimizer);

}  // namespace fist
