#include "fist/training/skill_trainer.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/common/rng.h"
#include "fist/models/allocator.h"
#include "fist/training/batches.h"
#include "fist/models/radam.h"
#include "fist/models/torch_setup.h"
#include "fist/models/model_file.h"
#include "fist/training/checkpoint.h"
#include "fist/training/training_loop.h"
#include "fist/training/window_sampler.h"

namespace fist {
namespace {

using Json = nlohmann::ordered_json;

constexpr int64_t kMaxValidationWindows = 8192;
constexpr uint64_t kValidationNoiseSeed = 0x76616c6964ULL;  // fixed z noise for comparable validation numbers
constexpr const char* kModelKind = "skill_model";

// Validation windows, evenly spaced over the held-out windows, in batches of at most `batch_size`.
std::vector<SkillBatch> validation_batches(const WindowSampler& sampler, int64_t batch_size) {
  const int64_t total = sampler.window_count();
  const int64_t count = std::min(total, kMaxValidationWindows);
  std::vector<SkillBatch> batches;
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  for (int64_t first = 0; first < count; first += batch_size) {
    const int64_t n = std::min(batch_size, count - first);
    SkillBatch b{torch::empty({n, sampler.horizon() + 1, sampler.state_dim()}, f32),
                 torch::empty({n, sampler.horizon(), sampler.action_dim()}, f32)};
    float* states = b.states.data_ptr<float>();
    float* actions = b.actions.data_ptr<float>();
    for (int64_t i = 0; i < n; ++i) {
      const int64_t index = (first + i) * total / count;
      sampler.copy_window(sampler.window_start(index), states + i * sampler.state_floats(),
                          actions + i * sampler.action_floats());
    }
    batches.push_back(std::move(b));
  }
  return batches;
}

// What trains in training mode: the body (encoder and decoder) unless it is frozen, and
// BatchNorm's running statistics unless they are frozen.
struct TrainModes {
  bool frozen_body = false;
  bool frozen_norm_statistics = false;
};

void set_modes(SkillModel& model, TrainModes modes) {
  model->train();
  if (modes.frozen_body) {
    model->encoder->eval();
    model->decoder->eval();
  }
  if (modes.frozen_norm_statistics)
    for (const auto& m : model->modules(/*include_self=*/false))
      if (auto* norm = m->as<torch::nn::BatchNorm1dImpl>()) norm->eval();
}

// Mean loss terms over the validation windows, prefixed "val_": eval mode, no gradients, fixed noise.
std::map<std::string, double> validate(SkillModel& model, const std::vector<SkillBatch>& batches, TrainModes modes) {
  TorchRngGuard keep_training_stream;
  torch::manual_seed(kValidationNoiseSeed);
  torch::NoGradGuard no_grad;
  model->eval();
  std::map<std::string, double> sums;
  int64_t windows = 0;
  for (const auto& b : batches) {
    for (const auto& [name, value] : model->loss(b).values()) sums[name] += value * static_cast<double>(b.size());
    windows += b.size();
  }
  set_modes(model, modes);
  std::map<std::string, double> out;
  for (const auto& [name, sum] : sums) out["val_" + name] = sum / static_cast<double>(windows);
  out["val_windows"] = static_cast<double>(windows);
  return out;
}

Json info_json(const SkillTrainingConfig& config, int64_t steps, const std::string& init_model) {
  Json j;
  j["horizon"] = config.horizon;
  j["steps"] = steps;
  j["sampling"] = window_sampling_name(config.sampling);
  if (!init_model.empty()) {
    j["init_model"] = init_model;
    j["finetune"] = config.finetune;
  }
  return j;
}

}  // namespace

namespace {

SkillModelInfo info_of(const ModelFile& file, const std::string& model_path) {
  SkillModelInfo info;
  info.model = skill_model_config_from_json(file.config_json, model_path + " (model config)");
  try {
    const auto j = nlohmann::json::parse(file.info_json);
    info.horizon = j.value("horizon", int64_t{10});
    info.steps = j.value("steps", int64_t{0});
  } catch (const nlohmann::json::exception& e) {
    throw Error(model_path + ": malformed model info: " + e.what());
  }
  return info;
}

}  // namespace

SkillModelInfo read_skill_model_info(const std::string& model_path) {
  return info_of(open_model_file(model_path, kModelKind), model_path);
}

SkillModel load_skill_model(const std::string& model_path, SkillModelInfo* info) {
  auto file = open_model_file(model_path, kModelKind);
  SkillModelInfo read = info_of(file, model_path);
  TorchRngGuard keep_caller_stream;  // construction draws initial weights: leave the caller's stream alone
  SkillModel model(read.model);
  load_model_weights(file, model_path, *model);
  model->eval();
  if (info) *info = std::move(read);
  return model;
}

TrainingResult train_skills(const Dataset& data, const SkillTrainingConfig& config, const std::string& out_dir,
                            const std::string& init_model) {
  return train_skills(data, config, out_dir, init_model, TrainingHooks{});
}

TrainingResult train_skills(const Dataset& data, const SkillTrainingConfig& given, const std::string& out_dir,
                            const std::string& init_model, const TrainingHooks& hooks) {
  keep_freed_memory_for_reuse();
  set_torch_threads(given.threads);
  SkillTrainingConfig config = given;
  config.validate();
  if (data.size() == 0) throw Error("train skills: the dataset is empty");
  data.validate("train skills: data");

  // The model: shapes from the data, or everything from the model being fine-tuned.
  const bool finetuning = !init_model.empty();
  if (finetuning) {
    const auto init = read_skill_model_info(init_model);
    config.model = init.model;
    if (init.model.state_dim != data.observation_dim() || init.model.action_dim != data.action_dim())
      throw Error(init_model + ": model is for states of " + std::to_string(init.model.state_dim) + " and actions of " +
                  std::to_string(init.model.action_dim) + " dims, the data has " +
                  std::to_string(data.observation_dim()) + " and " + std::to_string(data.action_dim()));
    if (init.horizon != config.horizon)
      throw Error(init_model + ": model was trained on windows of H = " + std::to_string(init.horizon) +
                  ", fine-tuning asks for H = " + std::to_string(config.horizon));
  } else {
    config.model.state_dim = data.observation_dim();
    config.model.action_dim = data.action_dim();
  }
  config.model.validate();
  const bool frozen_body = finetuning && config.finetune == "inverse";
  if (frozen_body && !config.model.with_inverse && !config.model.with_state_prior)
    throw Error(init_model + ": fine-tuning 'inverse' needs a model with an inverse model or state prior");

  // Windows, the validation split, and steps from epochs.
  const auto episodes = split_episodes(data);
  const auto split = split_for_validation(episodes, config.validation_fraction, derive_seed(config.seed, 2));
  const WindowSampler sampler(data, split.train, WindowSamplerOptions{config.horizon, config.sampling});
  std::unique_ptr<WindowSampler> validation_sampler;
  if (config.validation_fraction > 0) {
    try {
      validation_sampler =
          std::make_unique<WindowSampler>(data, split.validation, WindowSamplerOptions{config.horizon, config.sampling});
    } catch (const Error& e) {
      throw Error(std::string("train skills: the validation split holds no window: ") + e.what());
    }
  }
  // Data-parallel: batch_size windows per process, the global batch world_size times that.
  const std::shared_ptr<DataParallel> parallel = data_parallel();
  const int64_t world = parallel ? parallel->world_size() : 1;
  if (config.epochs > 0) {
    const double steps = std::ceil(config.epochs * static_cast<double>(sampler.window_count()) /
                                   static_cast<double>(config.batch_size * world));
    config.steps = std::max<int64_t>(1, static_cast<int64_t>(steps));
  }

  // config.json: the resolved config plus what identifies the inputs.
  Json inputs;
  inputs["data_episodes"] = episodes.size();
  inputs["train_windows"] = sampler.window_count();
  if (validation_sampler) inputs["validation_windows"] = validation_sampler->window_count();
  const RunPaths paths(out_dir);
  const auto lock = lock_training_run(out_dir, parallel.get(), config.progress);
  const RunStart start = prepare_training_run(paths, to_json(config), data, init_model, inputs, parallel.get());
  if (start == RunStart::Cached) return cached_training_result(paths);

  // Model and optimiser, seeded.
  seed_torch(config.seed);
  SkillModel model(config.model);
  if (finetuning) {
    auto file = open_model_file(init_model, kModelKind);
    load_model_weights(file, init_model, *model);
  }
  if (parallel) {
    parallel->broadcast_module(*model);
    model->use_global_batch(parallel, parallel->global_batch_norm());
  }
  std::vector<torch::Tensor> trainable;
  if (frozen_body) {
    for (auto& p : model->encoder->parameters()) p.set_requires_grad(false);
    for (auto& p : model->decoder->parameters()) p.set_requires_grad(false);
    if (model->inverse)
      for (auto& p : model->inverse->parameters()) trainable.push_back(p);
    if (model->state_prior)
      for (auto& p : model->state_prior->parameters()) trainable.push_back(p);
  } else {
    trainable = model->parameters();
  }
  std::unique_ptr<torch::optim::Optimizer> optimizer;
  if (config.optimizer == "radam")
    optimizer = std::make_unique<RAdam>(trainable, RAdamOptions(config.learning_rate));
  else
    optimizer = std::make_unique<torch::optim::Adam>(trainable, torch::optim::AdamOptions(config.learning_rate));
  const TrainModes modes{frozen_body, config.freeze_norm_statistics};
  set_modes(model, modes);

  Rng rng(derive_seed(config.seed, 1));
  const auto validation = validation_sampler ? validation_batches(*validation_sampler, config.batch_size)
                                             : std::vector<SkillBatch>{};
  TrainingLoopSpec spec =
      training_loop_spec(config, "train skills (" + out_dir + ")",
                         finetuning ? "finetune skills" : "train skills", hooks);
  spec.grad_clip_norm = config.grad_clip_norm;
  if (config.lr_schedule == "cosine") spec.cosine_lr = config.learning_rate;
  spec.parallel = parallel.get();
  if (validation_sampler) {
    spec.validate_every = config.validate_every;
    spec.validate = [&] {
      const auto values = validate(model, validation, modes);
      return LoopValues(values.begin(), values.end());
    };
  }
  const auto outcome = run_training_loop(paths, start, spec, *model, *optimizer, rng, [&](int64_t step) {
    SkillBatch batch = sample_skill_batch(sampler, rng, config.batch_size * world);
    if (parallel) batch = SkillBatch{parallel->shard(batch.states), parallel->shard(batch.actions)};
    SkillLosses losses = model->loss(batch);
    if (step == hooks.nan_at_step) {
      losses.rec = losses.rec * std::numeric_limits<double>::quiet_NaN();
      losses.total = losses.total + losses.rec;
    }
    const auto values = losses.values();
    return apply_step(values, step, spec, losses.total, trainable, *optimizer);
  });
  if (!outcome.finished) return outcome.result;

  return finish_training_run(paths, outcome.result, kModelKind, to_json(config.model),
                             info_json(config, config.steps, init_model).dump(), *model, parallel.get());
}

}  // namespace fist
