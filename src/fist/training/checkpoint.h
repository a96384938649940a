#pragma once
// What the two trainers share: the run directory contract (config.json, log.jsonl, checkpoint.pt,
// model.pt, result.json), checkpoints that resume bit-exactly (model, optimiser, the fist::Rng of
// the samplers and torch's CPU generator), model files that carry their own config, fingerprints of
// the inputs, and the non-finite-loss check.
#include <torch/torch.h>

#include <chrono>
#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "fist/common/progress.h"
#include "fist/common/rng.h"
#include "fist/data/dataset.h"
#include "fist/training/training_config.h"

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

// ---- model files: weights plus the model config, so a loader needs nothing else ----

// Writes `kind` ("skill_model", "distance_model"), `config_json` (the model config), `info_json`
// (anything else: horizon, training steps) and the module's parameters and buffers, atomically.
void save_model_file(const std::string& path, const std::string& kind, const std::string& config_json,
                     const std::string& info_json, const torch::nn::Module& model);

struct ModelFile {
  std::string kind, config_json, info_json;
  torch::serialize::InputArchive weights;  // pass to Module::load
};
// Opens a model file; throws fist::Error naming the file when it is missing, unreadable, or of
// another kind than `expected_kind`.
ModelFile open_model_file(const std::string& path, const std::string& expected_kind);
// Loads weights into `model`, with an error naming the file on a shape or name mismatch.
void load_model_weights(ModelFile& file, const std::string& path, torch::nn::Module& model);

// ---- the run directory ----

struct RunPaths {
  explicit RunPaths(const std::string& out_dir);
  std::string dir, config, log, checkpoint, model, result;
};

enum class RunStart { Fresh, Resume, Cached };

// Decides how a run in `paths.dir` starts, given its resolved config.json text:
//   config.json absent: Fresh (the directory is created and config.json written; a stray
//     checkpoint.pt or model.pt without a config.json is an error);
//   config.json equal (ignoring "threads" and "progress", which do not change the result, and the
//     spelling of inputs.init_model, whose fingerprint is compared):
//     Cached when model.pt and result.json exist, Resume when checkpoint.pt exists, Fresh otherwise;
//   config.json different: fist::Error naming the directory and the first differing keys.
RunStart prepare_run_directory(const RunPaths& paths, const std::string& config_json);
// The result of the finished run in `paths`, marked as coming from the cache.
TrainingResult cached_training_result(const RunPaths& paths);
// The result of a run at `steps`: its wall time and last metrics (model_path left to the caller).
struct LoopBookkeeping;
class LoopTimer;
TrainingResult training_result_at(int64_t steps, const LoopTimer& timer, const LoopBookkeeping& book);

// log.jsonl: one JSON object a line, flushed as written. On open, lines of an earlier session
// with "step" > keep_through_step are dropped (resume from step k keeps the log up to k; a fresh
// start passes -1 and begins an empty log).
class JsonlLog {
 public:
  JsonlLog(const std::string& path, int64_t keep_through_step);
  void write(const std::string& json_object);

 private:
  std::ofstream out_;
  std::string path_;
};

// ---- inputs and checks ----

// A 64-bit hash (hex) of a dataset's observations, actions and episode flags, recorded in
// config.json so a rerun on other data in the same directory is not mistaken for a cached run.
std::string dataset_fingerprint(const Dataset& data);
// A 64-bit hash (hex) of a file's bytes; throws fist::Error naming the file when unreadable.
std::string file_fingerprint(const std::string& path);

// Throws fist::Error("<what>: loss term '<name>' became <NaN|Inf> at step <step> ...") on the first
// non-finite value (the "total" entry, when others are present, is checked last so that the error
// names the term at fault).
void check_finite_losses(const std::vector<std::pair<std::string, double>>& values, int64_t step,
                         const std::string& what);
// True when every parameter and buffer of `module` is finite.
bool all_finite(const torch::nn::Module& module);

// Sets every parameter's gradient to undefined (cheaper than zeroing: backward then writes fresh
// gradients instead of accumulating into zeros).
void clear_gradients(const std::vector<torch::Tensor>& parameters);

// ---- the loop's bookkeeping, shared by both trainers ----

// Metric means over each log interval and the last logged values; saved in checkpoints (as JSON)
// so that a resumed run logs exactly what an uninterrupted one would.
struct LoopBookkeeping {
  int64_t step = 0;               // steps completed
  double elapsed_before = 0;      // training seconds of earlier sessions
  std::vector<std::pair<std::string, double>> sums;  // current interval, in the order the terms come
  int64_t count = 0;
  std::vector<std::pair<std::string, double>> latest;  // the last step's values (progress line)
  std::map<std::string, double> last_train, last_validation;

  void accumulate(const std::vector<std::pair<std::string, double>>& values);
  // Means over the interval (in order); they become last_train and the interval restarts.
  std::vector<std::pair<std::string, double>> finish_interval();
  std::map<std::string, double> final_metrics() const;  // last_train and last_validation together
  std::string to_json(double elapsed_total) const;
  static LoopBookkeeping from_json(const std::string& text, int64_t step, const std::string& source);
};

// Session timing, windows/s between log lines, and the progress line (fist::Progress) with the
// step, the latest loss terms and windows/s.
class LoopTimer {
 public:
  // `unit` names what a batch holds in the progress line ("windows", "pairs").
  LoopTimer(const LoopBookkeeping& book, int64_t total_steps, int64_t batch_size, const std::string& label,
            bool progress, const std::string& unit = "windows");
  double elapsed() const;  // earlier sessions plus this one, seconds
  // Training windows per second since the previous call (or the session start).
  double windows_per_second(int64_t step);
  void tick(int64_t step, const LoopBookkeeping& book);
  void finish(const LoopBookkeeping& book);

 private:
  std::string extra(int64_t step, const LoopBookkeeping& book) const;
  using Clock = std::chrono::steady_clock;
  double elapsed_before_;
  int64_t first_step_, total_steps_, batch_size_;
  Clock::time_point session_start_, interval_start_, last_progress_;
  int64_t interval_first_step_;
  std::string unit_;
  Progress progress_;
};

}  // namespace fist
