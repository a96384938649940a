#include "fist/training/action_policy_trainer.h"

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/models/allocator.h"
#include "fist/models/radam.h"
#include "fist/models/torch_setup.h"
#include "fist/models/model_file.h"
#include "fist/training/checkpoint.h"
#include "fist/training/training_loop.h"
#include "fist/training/window_sampler.h"

namespace fist {
namespace {
using Json = nlohmann::ordered_json;
constexpr const char* kModelKind = "action_policy";
}  // namespace

void ActionTrainingConfig::validate() const {
  if (horizon < 1) throw Error("action policy training: horizon must be >= 1");
  if (batch_size < 2) throw Error("action policy training: batch_size must be >= 2 (BatchNorm)");
  if (steps < 1 && epochs <= 0) throw Error("action policy training: steps or epochs must be positive");
  if (!(learning_rate > 0)) throw Error("action policy training: learning_rate must be positive");
  if (lr_schedule != "constant" && lr_schedule != "cosine")
    throw Error("action policy training: lr_schedule must be constant or cosine, got '" + lr_schedule + "'");
  if (checkpoint_every < 1 || log_every < 1) throw Error("action policy training: checkpoint_every and log_every must be >= 1");
  if (!(grad_clip_norm >= 0) || !std::isfinite(grad_clip_norm))
    throw Error("action policy training: grad_clip_norm must be >= 0 (0: no clipping), got " + std::to_string(grad_clip_norm));
}

std::string to_json(const ActionTrainingConfig& c) {
  Json j;
  j["model"] = Json::parse(to_json(c.model));
  j["horizon"] = c.horizon;
  j["batch_size"] = c.batch_size;
  j["steps"] = c.steps;
  j["epochs"] = c.epochs;
  j["learning_rate"] = c.learning_rate;
  if (c.lr_schedule != "constant") j["lr_schedule"] = c.lr_schedule;  // only when set: older runs keep their keys
  j["seed"] = c.seed;
  j["checkpoint_every"] = c.checkpoint_every;
  j["log_every"] = c.log_every;
  j["threads"] = c.threads;
  if (c.grad_clip_norm > 0) j["grad_clip_norm"] = c.grad_clip_norm;  // only when set: older runs keep their keys
  j["progress"] = c.progress;
  return j.dump(2);
}

ActionPolicy load_action_policy(const std::string& model_path) {
  auto file = open_model_file(model_path, kModelKind);
  const auto config = action_policy_config_from_json(file.config_json, model_path + " (model config)");
  TorchRngGuard keep_caller_stream;
  ActionPolicy model(config);
  load_model_weights(file, model_path, *model);
  model->eval();
  return model;
}

TrainingResult train_action_policy(const Dataset& data, const ActionTrainingConfig& given, const std::string& out_dir,
                                   const std::string& init_model, const TrainingHooks& hooks) {
  keep_freed_memory_for_reuse();
  set_torch_threads(given.threads);
  ActionTrainingConfig config = given;
  config.validate();
  if (data.size() == 0) throw Error("train action policy: the dataset is empty");
  data.validate("train action policy: data");
  const bool finetuning = !init_model.empty();
  if (finetuning) {
    auto file = open_model_file(init_model, kModelKind);
    config.model = action_policy_config_from_json(file.config_json, init_model + " (model config)");
    if (config.model.state_dim != data.observation_dim() || config.model.action_dim != data.action_dim())
      throw Error(init_model + ": model is for " + std::to_string(config.model.state_dim) + "-dim states and " +
                  std::to_string(config.model.action_dim) + "-dim actions, the data has " +
                  std::to_string(data.observation_dim()) + " and " + std::to_string(data.action_dim()));
  } else {
    config.model.state_dim = data.observation_dim();
    config.model.action_dim = data.action_dim();
  }
  config.model.validate();
  const auto episodes = split_episodes(data);
  const WindowSampler sampler(data, episodes, WindowSamplerOptions{config.horizon, WindowSampling::UniformWindow});
  // Data-parallel: batch_size windows per process, the global batch world_size times that.
  const std::shared_ptr<DataParallel> parallel = data_parallel();
  const int64_t world = parallel ? parallel->world_size() : 1;
  if (config.epochs > 0)
    config.steps = static_cast<int64_t>(std::ceil(config.epochs * static_cast<double>(sampler.window_count()) /
                                                  static_cast<double>(config.batch_size * world)));

  const RunPaths paths(out_dir);
  const auto lock = lock_training_run(out_dir, parallel.get(), config.progress);
  const RunStart start = prepare_training_run(paths, to_json(config), data, init_model, Json::object(), parallel.get());
  if (start == RunStart::Cached) return cached_training_result(paths);

  seed_torch(config.seed);
  ActionPolicy model(config.model);
  if (finetuning) {
    auto file = open_model_file(init_model, kModelKind);
    load_model_weights(file, init_model, *model);
  }
  if (parallel) {
    parallel->broadcast_module(*model);
    if (parallel->global_batch_norm()) use_global_batch_statistics(*model, parallel);
  }
  model->train();
  const auto trainable = model->parameters();
  RAdam optimizer(trainable, RAdamOptions(config.learning_rate));
  Rng rng(derive_seed(config.seed, 1));

  TrainingLoopSpec spec =
      training_loop_spec(config, "train action policy (" + out_dir + ")",
                         finetuning ? "finetune policy" : "train policy", hooks);
  spec.grad_clip_norm = config.grad_clip_norm;
  if (config.lr_schedule == "cosine") spec.cosine_lr = config.learning_rate;
  spec.parallel = parallel.get();
  const int64_t S = data.observation_dim(), A = data.action_dim(), H = config.horizon, B = config.batch_size * world;
  std::vector<float> windows_s(static_cast<size_t>(B * sampler.state_floats()));
  std::vector<float> windows_a(static_cast<size_t>(B * sampler.action_floats()));
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);

  auto outcome = run_training_loop(paths, start, spec, *model, optimizer, rng, [&](int64_t step) {
    sampler.sample_batch(rng, B, windows_s.data(), windows_a.data());
    auto states = torch::empty({B, S}, f32), actions = torch::empty({B, A}, f32);
    torch::Tensor goals;
    if (config.model.goal_conditioned) goals = torch::empty({B, S}, f32);
    for (int64_t b = 0; b < B; ++b) {
      const float* ws = windows_s.data() + b * sampler.state_floats();
      std::copy(ws, ws + S, states.data_ptr<float>() + b * S);
      if (goals.defined()) std::copy(ws + H * S, ws + (H + 1) * S, goals.data_ptr<float>() + b * S);
      const float* wa = windows_a.data() + b * sampler.action_floats();
      std::copy(wa, wa + A, actions.data_ptr<float>() + b * A);
    }
    if (parallel) {
      states = parallel->shard(states);
      actions = parallel->shard(actions);
      if (goals.defined()) goals = parallel->shard(goals);
    }
    auto loss = model->nll(states, goals, actions);
    if (step == hooks.nan_at_step) loss = loss * std::numeric_limits<double>::quiet_NaN();
    std::vector<std::pair<std::string, double>> values = {{"nll", loss.item<double>()}};
    return apply_step(values, step, spec, loss, trainable, optimizer);
  });
  if (!outcome.finished) return outcome.result;

  Json info;
  info["horizon"] = config.horizon;
  info["steps"] = config.steps;
  if (finetuning) info["init_model"] = init_model;
  return finish_training_run(paths, outcome.result, kModelKind, to_json(config.model), info.dump(), *model,
                             parallel.get());
}

}  // namespace fist
