#include "fist/training/training_config.h"

#include <cmath>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"
#include "fist/common/json_object_reader.h"

namespace fist {
namespace {

using Json = nlohmann::ordered_json;

using Reader = JsonObjectReader;

Json parse_text(const std::string& text, const std::string& source) {
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": not valid JSON: " + e.what());
  }
}

Json skill_model_json(const SkillModelConfig& c) {
  Json j;
  j["state_dim"] = c.state_dim;
  j["action_dim"] = c.action_dim;
  j["latent_dim"] = c.latent_dim;
  j["encoder_step_width"] = c.encoder_step_width;
  j["encoder_hidden"] = c.encoder_hidden;
  j["encoder_embed"] = c.encoder_embed;
  j["decoder_hidden"] = c.decoder_hidden;
  j["decoder_blocks"] = c.decoder_blocks;
  j["inverse_hidden"] = c.inverse_hidden;
  j["inverse_blocks"] = c.inverse_blocks;
  j["with_inverse"] = c.with_inverse;
  // Written only when set, so the keys of models that see the whole target stay as they were.
  if (c.inverse_goal_dims > 0) j["inverse_goal_dims"] = c.inverse_goal_dims;
  if (c.inverse_goal_relative) j["inverse_goal_relative"] = true;
  if (c.hidden_state_dims > 0) j["hidden_state_dims"] = c.hidden_state_dims;
  j["with_state_prior"] = c.with_state_prior;
  j["prior_hidden"] = c.prior_hidden;
  j["prior_blocks"] = c.prior_blocks;
  j["leaky_slope"] = c.leaky_slope;
  j["log_sigma_min"] = c.log_sigma_min;
  j["log_sigma_max"] = c.log_sigma_max;
  j["lstm_forget_bias"] = c.lstm_forget_bias;
  j["beta"] = c.beta;
  j["prior_loss"] = prior_loss_name(c.prior_loss);
  j["latent_reduction"] = latent_reduction_name(c.latent_reduction);
  return j;
}

void read_skill_model(Reader& r, SkillModelConfig& c) {
  r.integer("state_dim", c.state_dim);
  r.integer("action_dim", c.action_dim);
  r.integer("latent_dim", c.latent_dim);
  r.integer("encoder_step_width", c.encoder_step_width);
  r.integer("encoder_hidden", c.encoder_hidden);
  r.integer("encoder_embed", c.encoder_embed);
  r.integer("decoder_hidden", c.decoder_hidden);
  r.integer("decoder_blocks", c.decoder_blocks);
  r.integer("inverse_hidden", c.inverse_hidden);
  r.integer("inverse_blocks", c.inverse_blocks);
  r.boolean("with_inverse", c.with_inverse);
  r.integer("inverse_goal_dims", c.inverse_goal_dims);
  r.boolean("inverse_goal_relative", c.inverse_goal_relative);
  r.integer("hidden_state_dims", c.hidden_state_dims);
  r.boolean("with_state_prior", c.with_state_prior);
  r.integer("prior_hidden", c.prior_hidden);
  r.integer("prior_blocks", c.prior_blocks);
  r.number("leaky_slope", c.leaky_slope);
  r.number("log_sigma_min", c.log_sigma_min);
  r.number("log_sigma_max", c.log_sigma_max);
  r.number("lstm_forget_bias", c.lstm_forget_bias);
  r.number("beta", c.beta);
  r.choice("prior_loss", c.prior_loss, prior_loss_from_string);
  r.choice("latent_reduction", c.latent_reduction, latent_reduction_from_string);
  r.finish();
}

Json distance_model_json(const DistanceModelConfig& c) {
  Json j;
  j["state_dim"] = c.state_dim;
  j["hidden_dim"] = c.hidden_dim;
  j["hidden_layers"] = c.hidden_layers;
  j["embed_dim"] = c.embed_dim;
  return j;
}

void read_distance_model(Reader& r, DistanceModelConfig& c) {
  r.integer("state_dim", c.state_dim);
  r.integer("hidden_dim", c.hidden_dim);
  r.integer("hidden_layers", c.hidden_layers);
  r.integer("embed_dim", c.embed_dim);
  r.finish();
}

void require(bool ok, const std::string& message) {
  if (!ok) throw Error(message);
}

}  // namespace

SkillTrainingConfig SkillTrainingConfig::maze_preset() {
  SkillTrainingConfig c;
  c.model = SkillModelConfig::maze(4, 2);
  c.batch_size = 1024;
  c.sampling = WindowSampling::UniformWindow;
  return c;
}

SkillTrainingConfig SkillTrainingConfig::kitchen_preset() {
  SkillTrainingConfig c;
  c.model = SkillModelConfig::kitchen(60, 9);
  c.batch_size = 128;
  c.sampling = WindowSampling::UniformEpisode;
  return c;
}

SkillTrainingConfig SkillTrainingConfig::preset(const std::string& name) {
  if (name == "maze") return maze_preset();
  if (name == "kitchen") return kitchen_preset();
  throw Error("preset '" + name + "' is not one of: maze, kitchen");
}

void SkillTrainingConfig::validate() const {
  const std::string p = "skill training config: ";
  require(horizon >= 1, p + "horizon must be >= 1, got " + std::to_string(horizon));
  require(batch_size >= 2, p + "batch_size must be >= 2 (BatchNorm needs a batch), got " + std::to_string(batch_size));
  require(epochs > 0 || steps >= 1, p + "steps must be >= 1 (or epochs > 0), got " + std::to_string(steps));
  require(epochs >= 0 && std::isfinite(epochs), p + "epochs must be >= 0, got " + std::to_string(epochs));
  require(optimizer == "radam" || optimizer == "adam", p + "optimizer must be radam or adam, got '" + optimizer + "'");
  require(learning_rate > 0 && std::isfinite(learning_rate),
          p + "learning_rate must be > 0, got " + std::to_string(learning_rate));
  require(lr_schedule == "constant" || lr_schedule == "cosine",
          p + "lr_schedule must be constant or cosine, got '" + lr_schedule + "'");
  require(validation_fraction >= 0 && validation_fraction < 1,
          p + "validation_fraction must lie in [0, 1), got " + std::to_string(validation_fraction));
  require(validate_every >= 1 && checkpoint_every >= 1 && log_every >= 1,
          p + "validate_every, checkpoint_every and log_every must be >= 1");
  require(threads >= 1, p + "threads must be >= 1, got " + std::to_string(threads));
  require(finetune == "all" || finetune == "inverse", p + "finetune must be all or inverse, got '" + finetune + "'");
  require(grad_clip_norm >= 0 && std::isfinite(grad_clip_norm),
          p + "grad_clip_norm must be >= 0 (0: no clipping), got " + std::to_string(grad_clip_norm));
}

void DistanceTrainingConfig::validate() const {
  const std::string p = "distance training config: ";
  require(horizon >= 1, p + "horizon must be >= 1, got " + std::to_string(horizon));
  require(batch_size >= 2, p + "batch_size must be >= 2 (the other positives are the negatives), got " +
                               std::to_string(batch_size));
  require(steps >= 1, p + "steps must be >= 1, got " + std::to_string(steps));
  require(learning_rate > 0 && std::isfinite(learning_rate),
          p + "learning_rate must be > 0, got " + std::to_string(learning_rate));
  require(demo_fraction >= 0 && demo_fraction <= 1,
          p + "demo_fraction must lie in [0, 1], got " + std::to_string(demo_fraction));
  require(checkpoint_every >= 1 && log_every >= 1, p + "checkpoint_every and log_every must be >= 1");
  require(threads >= 1, p + "threads must be >= 1, got " + std::to_string(threads));
}

std::string to_json(const SkillModelConfig& config) { return skill_model_json(config).dump(2) + "\n"; }
std::string to_json(const DistanceModelConfig& config) { return distance_model_json(config).dump(2) + "\n"; }

std::string to_json(const SkillTrainingConfig& c) {
  Json j;
  j["model"] = skill_model_json(c.model);
  j["horizon"] = c.horizon;
  j["sampling"] = window_sampling_name(c.sampling);
  j["batch_size"] = c.batch_size;
  j["steps"] = c.steps;
  j["epochs"] = c.epochs;
  j["optimizer"] = c.optimizer;
  j["learning_rate"] = c.learning_rate;
  // Written only when not constant, so that the settings (and cache keys) of runs without it stay as they were.
  if (c.lr_schedule != "constant") j["lr_schedule"] = c.lr_schedule;
  j["seed"] = c.seed;
  j["validation_fraction"] = c.validation_fraction;
  j["validate_every"] = c.validate_every;
  j["checkpoint_every"] = c.checkpoint_every;
  j["log_every"] = c.log_every;
  j["threads"] = c.threads;
  j["finetune"] = c.finetune;
  // Written only when set, so that the settings (and cache keys) of runs without it stay as they were.
  if (c.grad_clip_norm > 0) j["grad_clip_norm"] = c.grad_clip_norm;
  if (c.freeze_norm_statistics) j["freeze_norm_statistics"] = true;  // only when set, as above
  j["progress"] = c.progress;
  return j.dump(2) + "\n";
}

std::string to_json(const DistanceTrainingConfig& c) {
  Json j;
  j["model"] = distance_model_json(c.model);
  j["horizon"] = c.horizon;
  j["offset"] = positive_offset_name(c.offset);
  j["batch_size"] = c.batch_size;
  j["steps"] = c.steps;
  j["learning_rate"] = c.learning_rate;
  j["seed"] = c.seed;
  j["demo_fraction"] = c.demo_fraction;
  j["checkpoint_every"] = c.checkpoint_every;
  j["log_every"] = c.log_every;
  j["threads"] = c.threads;
  j["progress"] = c.progress;
  return j.dump(2) + "\n";
}

std::string to_json(const TrainingResult& r) {
  Json j;
  j["steps"] = r.steps;
  j["wall_seconds"] = r.wall_seconds;
  Json metrics = Json::object();
  for (const auto& [k, v] : r.final_metrics) metrics[k] = std::isfinite(v) ? Json(v) : Json(nullptr);
  j["final_metrics"] = metrics;
  j["model_path"] = r.model_path;
  return j.dump(2) + "\n";
}

SkillTrainingConfig skill_training_config_from_json(const std::string& text, const std::string& source) {
  return skill_training_config_from_json(text, source, SkillTrainingConfig{});
}

SkillTrainingConfig skill_training_config_from_json(const std::string& text, const std::string& source,
                                                    const SkillTrainingConfig& base) {
  const Json j = parse_text(text, source);
  SkillTrainingConfig c = base;
  Reader r(j, source, "");
  if (const Json* m = r.object("model")) {
    Reader mr(*m, source, "model.");
    read_skill_model(mr, c.model);
  }
  r.integer("horizon", c.horizon);
  r.choice("sampling", c.sampling, window_sampling_from_string);
  r.integer("batch_size", c.batch_size);
  r.integer("steps", c.steps);
  r.number("epochs", c.epochs);
  r.string("optimizer", c.optimizer);
  r.number("learning_rate", c.learning_rate);
  r.string("lr_schedule", c.lr_schedule);
  r.integer("seed", c.seed);
  r.number("validation_fraction", c.validation_fraction);
  r.integer("validate_every", c.validate_every);
  r.integer("checkpoint_every", c.checkpoint_every);
  r.integer("log_every", c.log_every);
  r.integer("threads", c.threads);
  r.string("finetune", c.finetune);
  r.number("grad_clip_norm", c.grad_clip_norm);
  r.boolean("freeze_norm_statistics", c.freeze_norm_statistics);
  r.boolean("progress", c.progress);
  r.ignore("inputs");
  r.ignore("code");  // the build that wrote a run's config.json
  r.finish();
  try {
    c.validate();
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  return c;
}

DistanceTrainingConfig distance_training_config_from_json(const std::string& text, const std::string& source) {
  return distance_training_config_from_json(text, source, DistanceTrainingConfig{});
}

DistanceTrainingConfig distance_training_config_from_json(const std::string& text, const std::string& source,
                                                          const DistanceTrainingConfig& base) {
  const Json j = parse_text(text, source);
  DistanceTrainingConfig c = base;
  Reader r(j, source, "");
  if (const Json* m = r.object("model")) {
    Reader mr(*m, source, "model.");
    read_distance_model(mr, c.model);
  }
  r.integer("horizon", c.horizon);
  r.choice("offset", c.offset, positive_offset_from_string);
  r.integer("batch_size", c.batch_size);
  r.integer("steps", c.steps);
  r.number("learning_rate", c.learning_rate);
  r.integer("seed", c.seed);
  r.number("demo_fraction", c.demo_fraction);
  r.integer("checkpoint_every", c.checkpoint_every);
  r.integer("log_every", c.log_every);
  r.integer("threads", c.threads);
  r.boolean("progress", c.progress);
  r.ignore("inputs");
  r.ignore("code");  // the build that wrote a run's config.json
  r.finish();
  try {
    c.validate();
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  return c;
}

SkillModelConfig skill_model_config_from_json(const std::string& text, const std::string& source) {
  const Json j = parse_text(text, source);
  SkillModelConfig c;
  Reader r(j, source, "");
  read_skill_model(r, c);
  return c;
}

DistanceModelConfig distance_model_config_from_json(const std::string& text, const std::string& source) {
  const Json j = parse_text(text, source);
  DistanceModelConfig c;
  Reader r(j, source, "");
  read_distance_model(r, c);
  return c;
}

TrainingResult training_result_from_json(const std::string& text, const std::string& source) {
  const Json j = parse_text(text, source);
  TrainingResult result;
  Reader r(j, source, "");
  r.integer("steps", result.steps);
  r.number("wall_seconds", result.wall_seconds);
  r.string("model_path", result.model_path);
  if (const Json* m = r.object("final_metrics")) {
    if (!m->is_object()) r.fail("key 'final_metrics'", "must be an object");
    for (auto it = m->begin(); it != m->end(); ++it)
      result.final_metrics[it.key()] =
          it->is_number() ? it->get<double>() : std::numeric_limits<double>::quiet_NaN();
  }
  r.finish();
  return result;
}

}  // namespace fist
