#include "fist/training/distance_trainer.h"

#include <cmath>
#include <limits>
#include <memory>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/rng.h"
#include "fist/models/allocator.h"
#include "fist/models/torch_setup.h"
#include "fist/models/model_file.h"
#include "fist/training/checkpoint.h"
#include "fist/training/training_loop.h"
#include "fist/training/window_sampler.h"

namespace fist {
namespace {

using Json = nlohmann::ordered_json;
constexpr const char* kModelKind = "distance_model";

torch::Tensor labels_for(int64_t rows) { return torch::arange(rows, torch::TensorOptions().dtype(torch::kLong)); }

}  // namespace

DistanceModelConfig read_distance_model_config(const std::string& model_path) {
  auto file = open_model_file(model_path, kModelKind);
  return distance_model_config_from_json(file.config_json, model_path + " (model config)");
}

DistanceModel load_distance_model(const std::string& model_path) {
  auto file = open_model_file(model_path, kModelKind);
  const auto config = distance_model_config_from_json(file.config_json, model_path + " (model config)");
  TorchRngGuard keep_caller_stream;  // construction draws initial weights
  DistanceModel model(config);
  load_model_weights(file, model_path, *model);
  model->eval();
  return model;
}

double distance_top1(DistanceModel& model, const DistanceBatch& batch) {
  torch::NoGradGuard no_grad;
  const auto logits = model->logits(batch.anchors, batch.positives);
  return logits.argmax(1).eq(labels_for(logits.size(0))).to(torch::kFloat64).mean().item<double>();
}

TrainingResult train_distance(const Dataset& data, const Dataset* demos, const DistanceTrainingConfig& config,
                              const std::string& out_dir, const std::string& init_model) {
  return train_distance(data, demos, config, out_dir, init_model, TrainingHooks{});
}

TrainingResult train_distance(const Dataset& data, const Dataset* demos, const DistanceTrainingConfig& given,
                              const std::string& out_dir, const std::string& init_model, const TrainingHooks& hooks) {
  keep_freed_memory_for_reuse();
  set_torch_threads(given.threads);
  DistanceTrainingConfig config = given;
  config.validate();
  if (data.size() == 0) throw Error("train distance: the dataset is empty");
  data.validate("train distance: data");
  if (demos) demos->validate("train distance: demos");
  const bool finetuning = !init_model.empty();
  if (finetuning) {
    config.model = read_distance_model_config(init_model);
    if (config.model.state_dim != data.observation_dim())
      throw Error(init_model + ": model is for states of " + std::to_string(config.model.state_dim) +
                  " dims, the data has " + std::to_string(data.observation_dim()));
  } else {
    config.model.state_dim = data.observation_dim();
  }
  config.model.validate();
  if (demos && demos->observation_dim() != data.observation_dim())
    throw Error("train distance: demos have states of " + std::to_string(demos->observation_dim()) +
                " dims, the data " + std::to_string(data.observation_dim()));

  const PairSamplerOptions pair_options{config.horizon, WindowSampling::UniformWindow, config.offset};
  const auto episodes = split_episodes(data);
  const DistancePairSampler sampler(data, episodes, pair_options);
  std::unique_ptr<DistancePairSampler> demo_sampler;
  // Data-parallel: batch_size pairs per process, the global batch world_size times that; each
  // process's anchors are scored against every process's positives, as one global batch's are.
  const std::shared_ptr<DataParallel> parallel = data_parallel();
  const int64_t world = parallel ? parallel->world_size() : 1;
  const int64_t global_batch = config.batch_size * world;
  int64_t demo_rows = 0;
  if (demos && config.demo_fraction > 0) {
    try {
      demo_sampler = std::make_unique<DistancePairSampler>(*demos, split_episodes(*demos), pair_options);
    } catch (const Error& e) {
      throw Error(std::string("train distance: the demos offer no pair: ") + e.what());
    }
    demo_rows = std::llround(config.demo_fraction * static_cast<double>(global_batch));
  }
  const int64_t data_rows = global_batch - demo_rows;

  Json inputs;
  inputs["data_episodes"] = episodes.size();
  if (demos) {
    inputs["demo_rows"] = demos->size();
    inputs["demo_fingerprint"] = dataset_fingerprint(*demos);
    if (!demos->observation_keys.empty()) inputs["demo_observation_keys"] = observation_key_pairs(*demos);
    inputs["demo_pairs_per_batch"] = demo_rows;
  }
  const RunPaths paths(out_dir);
  const auto lock = lock_training_run(out_dir, parallel.get(), config.progress);
  const RunStart start = prepare_training_run(paths, to_json(config), data, init_model, inputs, parallel.get());
  if (start == RunStart::Cached) return cached_training_result(paths);

  seed_torch(config.seed);
  DistanceModel model(config.model);
  if (finetuning) {
    auto file = open_model_file(init_model, kModelKind);
    load_model_weights(file, init_model, *model);
  }
  if (parallel) parallel->broadcast_module(*model);
  model->train();
  const auto trainable = model->parameters();
  torch::optim::Adam optimizer(trainable, torch::optim::AdamOptions(config.learning_rate));

  Rng rng(derive_seed(config.seed, 1));
  TrainingLoopSpec spec =
      training_loop_spec(config, "train distance (" + out_dir + ")",
                         finetuning ? "finetune distance" : "train distance", hooks);
  spec.unit = "pairs";
  spec.parallel = parallel.get();
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  const int64_t state_dim = config.model.state_dim;
  const auto labels =
      parallel ? labels_for(config.batch_size) + config.batch_size * parallel->rank() : labels_for(config.batch_size);

  auto outcome = run_training_loop(paths, start, spec, *model, optimizer, rng, [&](int64_t step) {
    DistanceBatch batch{torch::empty({global_batch, state_dim}, f32), torch::empty({global_batch, state_dim}, f32)};
    float* anchors = batch.anchors.data_ptr<float>();
    float* positives = batch.positives.data_ptr<float>();
    if (data_rows > 0) sampler.sample_pairs(rng, data_rows, anchors, positives);
    if (demo_rows > 0)
      demo_sampler->sample_pairs(rng, demo_rows, anchors + data_rows * state_dim, positives + data_rows * state_dim);

    const auto logits =
        parallel ? model->logits_of_embeddings(model->embed(parallel->shard(batch.anchors)),
                                               parallel->gather_rows(model->embed(parallel->shard(batch.positives))))
                 : model->logits(batch.anchors, batch.positives);
    auto loss = torch::nn::functional::cross_entropy(logits, labels);
    if (step == hooks.nan_at_step) loss = loss * std::numeric_limits<double>::quiet_NaN();
    const double top1 = logits.detach().argmax(1).eq(labels).to(torch::kFloat64).mean().item<double>();
    std::vector<std::pair<std::string, double>> values = {{"infonce", loss.item<double>()}, {"top1", top1}};
    return apply_step(values, step, spec, loss, trainable, optimizer);
  });
  if (!outcome.finished) return outcome.result;

  Json info;
  info["horizon"] = config.horizon;
  info["offset"] = positive_offset_name(config.offset);
  info["steps"] = config.steps;
  if (finetuning) info["init_model"] = init_model;
  return finish_training_run(paths, outcome.result, kModelKind, to_json(config.model), info.dump(), *model,
                             parallel.get());
}

}  // namespace fist
