#include "fist/training/training_loop.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <optional>

#include "fist/common/atomic_file.h"
#include "fist/common/build_info.h"
#include "fist/models/model_file.h"
#include "fist/common/error.h"

namespace fist {

std::unique_ptr<FileLock> lock_training_run(const std::string& out_dir, const DataParallel* parallel, bool progress) {
  if (parallel && parallel->rank() != 0) return nullptr;
  return std::make_unique<FileLock>(out_dir + "/.lock", progress ? "waiting for another process training " + out_dir : "");
}

RunStart prepare_training_run(const RunPaths& paths, const std::string& resolved_config_json, const Dataset& data,
                              const std::string& init_model, const nlohmann::ordered_json& extra_inputs,
                              DataParallel* parallel) {
  nlohmann::ordered_json resolved = nlohmann::ordered_json::parse(resolved_config_json);
  nlohmann::ordered_json inputs;
  inputs["data_rows"] = data.size();
  inputs["data_fingerprint"] = dataset_fingerprint(data);
  // A dictionary observation's flattening, so the order the model expects is on record.
  if (!data.observation_keys.empty()) inputs["observation_keys"] = observation_key_pairs(data);
  for (const auto& [key, value] : extra_inputs.items()) inputs[key] = value;
  if (!init_model.empty()) {
    inputs["init_model"] = init_model;
    inputs["init_model_fingerprint"] = file_fingerprint(init_model);
  }
  if (parallel) {
    inputs["world_size"] = parallel->world_size();
    if (!parallel->global_batch_norm()) inputs["batchnorm"] = "local";
  }
  resolved["inputs"] = inputs;
  // The code that started the run (a resumed or cached run keeps the first; the settings decide reuse).
  resolved["code"] = nlohmann::ordered_json::parse(build_info_json().dump());
  if (!parallel) return prepare_run_directory(paths, resolved.dump(2) + "\n");
  // Rank 0 writes config.json (or checks it against a run already there) before the others read it.
  if (!parallel->is_main()) parallel->barrier();
  const RunStart start = prepare_run_directory(paths, resolved.dump(2) + "\n");
  if (parallel->is_main()) parallel->barrier();
  return start;
}

LoopValues apply_step(LoopValues values, int64_t step, const TrainingLoopSpec& spec, const torch::Tensor& loss,
                      const std::vector<torch::Tensor>& trainable, torch::optim::Optimizer& optimizer) {
  if (spec.parallel) spec.parallel->average_values(values);  // so that every process stops alike
  check_finite_losses(values, step, spec.what);
  clear_gradients(trainable);
  loss.backward();
  if (spec.parallel) spec.parallel->average_gradients(trainable);
  if (spec.grad_clip_norm > 0) torch::nn::utils::clip_grad_norm_(trainable, spec.grad_clip_norm);
  if (spec.cosine_lr > 0) {
    const double progress = static_cast<double>(step - 1) / static_cast<double>(std::max<int64_t>(spec.steps, 1));
    const double lr = spec.cosine_lr * 0.5 * (1.0 + std::cos(M_PI * progress));
    for (auto& group : optimizer.param_groups()) group.options().set_lr(lr);
  }
  optimizer.step();
  return values;
}

TrainingResult finish_training_run(const RunPaths& paths, TrainingResult result, const std::string& kind,
                                   const std::string& model_config_json, const std::string& info_json,
                                   torch::nn::Module& model, DataParallel* parallel) {
  result.model_path = paths.model;
  if (parallel) {
    result.rank = parallel->rank();
    result.world_size = parallel->world_size();
  }
  if (!parallel || parallel->is_main()) {
    save_model_file(paths.model, kind, model_config_json, info_json, model);
    write_text_atomically(paths.result, to_json(result));
  }
  if (parallel) parallel->barrier();
  return result;
}

TrainingLoopOutcome run_training_loop(const RunPaths& paths, RunStart start, const TrainingLoopSpec& spec,
                                      torch::nn::Module& model, torch::optim::Optimizer& optimizer, Rng& rng,
                                      const TrainingStep& step_fn) {
  LoopBookkeeping book;
  if (start == RunStart::Resume) {
    TrainerState state = load_checkpoint(paths.checkpoint, model, optimizer);
    rng.set_state(state.rng);
    set_torch_cpu_rng_state(state.torch_rng);
    book = LoopBookkeeping::from_json(state.extra_json, state.step, paths.checkpoint);
    if (book.step > spec.steps)
      throw Error(paths.checkpoint + ": checkpoint is at step " + std::to_string(book.step) + ", beyond the run's " +
                  std::to_string(spec.steps) + " steps");
  }
  const bool main = !spec.parallel || spec.parallel->is_main();
  std::optional<JsonlLog> log;
  if (main) log.emplace(paths.log, start == RunStart::Resume ? book.step : -1);
  const int64_t world = spec.parallel ? spec.parallel->world_size() : 1;
  LoopTimer timer(book, spec.steps, spec.batch_size * world, spec.label, spec.progress && main, spec.unit);

  for (int64_t step = book.step + 1; step <= spec.steps; ++step) {
    const auto values = step_fn(step);
    book.accumulate(values);
    const bool last = step == spec.steps;
    if (step % spec.log_every == 0 || last) {
      nlohmann::ordered_json line;
      line["step"] = step;
      for (const auto& [k, v] : book.finish_interval()) line[k] = v;
      line["windows_per_second"] = timer.windows_per_second(step);
      line["lr"] = optimizer.param_groups()[0].options().get_lr();
      line["elapsed"] = timer.elapsed();
      if (log) log->write(line.dump());
    }
    // Every process validates (rank 0 logs it), so that their torch generators stay in step.
    if (spec.validate && ((spec.validate_every > 0 && step % spec.validate_every == 0) || last)) {
      const LoopValues values = spec.validate();
      nlohmann::ordered_json line;
      line["kind"] = "validation";
      line["step"] = step;
      book.last_validation.clear();
      for (const auto& [k, v] : values) book.last_validation[k] = v;
      for (const auto& [k, v] : book.last_validation) line[k] = v;
      line["elapsed"] = timer.elapsed();
      if (log) log->write(line.dump());
    }
    book.step = step;
    if (step % spec.checkpoint_every == 0 || last) {
      if (!all_finite(model))
        throw Error(spec.what + ": parameters became non-finite by step " + std::to_string(step) +
                    "; training stopped (the last checkpoint written before it is kept)");
      TrainerState state;
      state.step = step;
      state.rng = rng.state();
      state.extra_json = book.to_json(timer.elapsed());
      if (main) save_checkpoint(paths.checkpoint, model, optimizer, state);
    }
    timer.tick(step, book);
    if (step == spec.stop_after_step && !last) return {training_result_at(step, timer, book), false};
  }
  timer.finish(book);
  return {training_result_at(spec.steps, timer, book), true};
}

}  // namespace fist
