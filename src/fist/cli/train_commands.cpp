// `fist train skills|distance ...` and `fist finetune ...`: skill-model pretraining, fine-tuning on
// demos, and the contrastive distance. Settings come from a preset, a JSON config file (--config)
// and flags, in that order (flags win); the resolved config is saved as <out>/config.json.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "fist/cli/args.h"
#include "fist/cli/dataset_flags.h"
#include "fist/cli/commands.h"
#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/data/hdf5_io.h"
#include "fist/training/distance_trainer.h"
#include "fist/training/skill_trainer.h"

namespace fist::cli {
namespace {

namespace fs = std::filesystem;

Dataset load_data(const std::string& path, double split_jumps, const Args& args) {
  Dataset data = read_dataset(path, read_options(args, /*load_infos=*/false));
  if (split_jumps > 0) {
    // Mark an episode end wherever consecutive positions jump, so the trainers' split sees it
    // (the final observations, one per episode before, no longer match; training needs none).
    data.final_observations = Array2D();
    EpisodeSplitOptions split;
    split.position_jump = split_jumps;
    for (const auto& e : split_episodes(data, split))
      if (!data.terminals[static_cast<size_t>(e.end - 1)]) data.timeouts[static_cast<size_t>(e.end - 1)] = 1;
  }
  return data;
}

// True when the JSON config file sets `key` at the top level.
bool file_sets(const std::string& text, const std::string& key) {
  try {
    const auto j = nlohmann::json::parse(text);
    return j.is_object() && j.contains(key);
  } catch (const nlohmann::json::exception&) {
    return false;  // the config parser reports it
  }
}

int64_t positive(const Args& args, const std::string& name) {
  const int64_t v = args.integer(name);
  if (v < 1) throw UsageError("--" + name + " must be at least 1, got " + std::to_string(v));
  return v;
}

// Options shared by the skill commands; each is applied only when given.
void declare_skill_options(Args& args) {
  args.option("config", "", "JSON config file (keys as in config.json; flags override it)")
      .option("steps", "", "optimiser steps (default 10000; fine-tuning: 50 epochs)")
      .option("epochs", "", "passes over the training windows instead of --steps: steps = ceil(E * windows / batch)", "E")
      .option("batch", "", "windows per batch (preset maze 1024, kitchen 128; fine-tuning 128)", "N")
      .option("seed", "", "seed for initialisation, sampling and the validation split (default 0)")
      .option("threads", "", "torch threads (default 1; results are bit-reproducible on 1)")
      .option("optimizer", "", "radam (the authors' code, default) or adam")
      .option("lr", "", "learning rate (default 0.001)")
      .option("lr-schedule", "", "constant (default) or cosine (falls to 0 over the run's steps)")
      .option("grad-clip", "", "clip the gradients' global norm to this before each step (default 0: never)")
      .flag("freeze-norm", "BatchNorm layers keep their running statistics (normalise with them, never update them); their scale and shift still train")
      .option("validation", "", "fraction of the data held out for validation (default 0: none)", "X")
      .option("validate-every", "", "steps between validation passes (default 500)")
      .option("checkpoint-every", "", "steps between checkpoints (default 500)")
      .option("log-every", "", "steps between log.jsonl lines (default 50)")
      .option("split-jumps", "0", "also end episodes where consecutive positions jump by more than this")
      .flag("quiet", "no progress line");
  add_observation_keys_option(args);
}

void apply_skill_flags(const Args& args, SkillTrainingConfig& c) {
  if (args.given("steps") && args.given("epochs")) throw UsageError("give --steps or --epochs, not both");
  if (args.given("steps")) {
    c.steps = positive(args, "steps");
    c.epochs = 0;
  }
  if (args.given("epochs")) {
    c.epochs = args.number("epochs");
    if (!(c.epochs > 0)) throw UsageError("--epochs must be positive");
  }
  if (args.given("batch")) c.batch_size = positive(args, "batch");
  if (args.given("seed")) c.seed = args.seed("seed");
  if (args.given("threads")) c.threads = static_cast<int>(positive(args, "threads"));
  if (args.given("optimizer")) c.optimizer = args.str("optimizer");
  if (args.given("lr")) c.learning_rate = args.number("lr");
  if (args.given("lr-schedule")) c.lr_schedule = args.str("lr-schedule");
  if (args.given("grad-clip")) c.grad_clip_norm = args.number("grad-clip");
  if (args.is_set("freeze-norm")) c.freeze_norm_statistics = true;
  if (args.given("validation")) c.validation_fraction = args.number("validation");
  if (args.given("validate-every")) c.validate_every = positive(args, "validate-every");
  if (args.given("checkpoint-every")) c.checkpoint_every = positive(args, "checkpoint-every");
  if (args.given("log-every")) c.log_every = positive(args, "log-every");
  if (args.is_set("quiet")) c.progress = false;
}

// Overlays the --config file on `c`; returns the file's text ("" without one).
std::string apply_config_file(const Args& args, SkillTrainingConfig& c) {
  if (!args.given("config")) return "";
  const std::string path = args.str("config");
  const std::string text = read_text_file(path);
  c = skill_training_config_from_json(text, path, c);
  return text;
}

void report(const char* what, const TrainingResult& r, int64_t batch_size) {
  if (r.rank != 0) return;  // a data-parallel run reports once, from rank 0
  std::string metrics;
  char buf[96];
  for (const auto& [k, v] : r.final_metrics) {
    if (k == "val_windows") continue;
    std::snprintf(buf, sizeof buf, "%s%s %.5g", metrics.empty() ? "" : ", ", k.c_str(), v);
    metrics += buf;
  }
  if (r.from_cache) {
    std::printf("%s: already trained (%lld steps, cached): %s\n  model: %s\n", what,
                static_cast<long long>(r.steps), metrics.c_str(), r.model_path.c_str());
    return;
  }
  const double rate =
      r.wall_seconds > 0 ? static_cast<double>(r.steps * batch_size * r.world_size) / r.wall_seconds : 0.0;
  std::printf("%s: %lld steps in %.1f s (%.0f windows/s overall): %s\n  model: %s\n", what,
              static_cast<long long>(r.steps), r.wall_seconds, rate, metrics.c_str(), r.model_path.c_str());
}

int train_skills_command(const Argv& argv) {
  Args args("fist train skills --data FILE --out DIR [options]",
            "Pretrains the FIST skill model (LSTM skill encoder, skill decoder, inverse skill model q(z | s_t, "
            "s_t+H)) on an offline dataset. Writes DIR/config.json, log.jsonl, checkpoint.pt, model.pt and "
            "result.json; rerunning with the same settings resumes an interrupted run or returns the finished one.");
  args.required("data", "offline dataset (D4RL or Minari HDF5)")
      .required("out", "output directory of the run")
      .option("preset", "maze", "maze (batch 1024, E 32, 3 decoder blocks, beta 0.01, uniform windows) or kitchen "
                                "(batch 128, E 128, 5 blocks, beta 5e-4, uniform episode then window)");
  declare_skill_options(args);
  args.option("horizon", "", "H: actions per skill window (default 10)")
      .option("sampling", "", "window (uniform over all windows) or episode (uniform episode, then window)")
      .option("prior-loss", "", "detached_nll (the authors' code, default) or analytic_kl (the paper's KL)")
      .option("beta", "", "weight of KL(q(z | window) || N(0, I)) (preset's: maze 0.01, kitchen 5e-4)", "X")
      .option("latent-dim", "", "Z, the skill dimension (default 10)")
      .option("inverse-goal-dims", "", "the inverse model reads only the first K coordinates of s_t+H (e.g. 2: a "
                                       "maze's x, y); default 0, the whole state (the paper)", "K")
      .flag("inverse-goal-relative", "the inverse model reads s_t+H minus s_t (over the coordinates it reads)")
      .option("hidden-state-dims", "", "the networks read the state's first K coordinates as 0 (e.g. 2: a maze's "
                                       "x, y, so skills are the same anywhere); default 0", "K")
      .flag("state-prior", "also train the state-only skill prior p(z | s_t) (the SPiRL baseline)")
      .flag("no-inverse", "leave out the inverse skill model q(z | s_t, s_t+H)");
  if (!args.parse(argv)) return 0;

  SkillTrainingConfig c = SkillTrainingConfig::preset(args.str("preset"));
  apply_config_file(args, c);
  apply_skill_flags(args, c);
  if (args.given("horizon")) c.horizon = positive(args, "horizon");
  if (args.given("sampling")) c.sampling = window_sampling_from_string(args.str("sampling"));
  if (args.given("prior-loss")) c.model.prior_loss = prior_loss_from_string(args.str("prior-loss"));
  if (args.given("beta")) c.model.beta = args.number("beta");
  if (args.given("latent-dim")) c.model.latent_dim = positive(args, "latent-dim");
  if (args.given("inverse-goal-dims")) c.model.inverse_goal_dims = args.integer("inverse-goal-dims");
  if (args.is_set("inverse-goal-relative")) c.model.inverse_goal_relative = true;
  if (args.given("hidden-state-dims")) c.model.hidden_state_dims = args.integer("hidden-state-dims");
  if (args.is_set("state-prior")) c.model.with_state_prior = true;
  if (args.is_set("no-inverse")) c.model.with_inverse = false;
  c.validate();

  const Dataset data = load_data(args.str("data"), args.number("split-jumps"), args);
  const auto result = train_skills(data, c, args.str("out"));
  report("train skills", result, c.batch_size);
  return 0;
}

int train_distance_command(const Argv& argv) {
  Args args("fist train distance --data FILE --out DIR [--demos FILE --from DIR/model.pt] [options]",
            "Trains the contrastive distance h(s) of FIST with InfoNCE on (s_t, s_t+H) pairs from the offline "
            "data; with --demos, part of every batch comes from the demos (fine-tuning when --from is given). "
            "Same output directory contract as 'fist train skills'.");
  args.required("data", "offline dataset (D4RL or Minari HDF5)")
      .required("out", "output directory of the run")
      .option("demos", "", "demonstrations to mix into every batch")
      .option("from", "", "model.pt of a distance run to start from (fine-tuning)")
      .option("config", "", "JSON config file (keys as in config.json; flags override it)")
      .option("steps", "", "optimiser steps (default 5000)")
      .option("batch", "", "pairs per batch (default 1024)")
      .option("lr", "", "Adam learning rate (default 0.001)")
      .option("seed", "", "seed (default 0)")
      .option("threads", "", "torch threads (default 1)")
      .option("horizon", "", "H: the positive is H steps after the anchor (default 10)")
      .option("offset", "", "horizon (exactly H later, default) or uniform (1..H later)")
      .option("demo-fraction", "", "fraction of each batch drawn from --demos (default 0.5)")
      .option("embed-dim", "", "dimension of h(s) (default 32)")
      .option("hidden", "", "width of the hidden layers (default 128)")
      .option("checkpoint-every", "", "steps between checkpoints (default 500)")
      .option("log-every", "", "steps between log.jsonl lines (default 50)")
      .option("split-jumps", "0", "also end episodes where consecutive positions jump by more than this")
      .flag("quiet", "no progress line");
  add_observation_keys_option(args);
  if (!args.parse(argv)) return 0;

  DistanceTrainingConfig c;
  if (args.given("config")) {
    const std::string path = args.str("config");
    c = distance_training_config_from_json(read_text_file(path), path, c);
  }
  if (args.given("steps")) c.steps = positive(args, "steps");
  if (args.given("batch")) c.batch_size = positive(args, "batch");
  if (args.given("lr")) c.learning_rate = args.number("lr");
  if (args.given("seed")) c.seed = args.seed("seed");
  if (args.given("threads")) c.threads = static_cast<int>(positive(args, "threads"));
  if (args.given("horizon")) c.horizon = positive(args, "horizon");
  if (args.given("offset")) c.offset = positive_offset_from_string(args.str("offset"));
  if (args.given("demo-fraction")) c.demo_fraction = args.number("demo-fraction");
  if (args.given("embed-dim")) c.model.embed_dim = positive(args, "embed-dim");
  if (args.given("hidden")) c.model.hidden_dim = positive(args, "hidden");
  if (args.given("checkpoint-every")) c.checkpoint_every = positive(args, "checkpoint-every");
  if (args.given("log-every")) c.log_every = positive(args, "log-every");
  if (args.is_set("quiet")) c.progress = false;
  c.validate();

  const double jumps = args.number("split-jumps");
  const Dataset data = load_data(args.str("data"), jumps, args);
  Dataset demos;
  if (!args.str("demos").empty()) demos = load_data(args.str("demos"), jumps, args);
  const auto result = train_distance(data, args.str("demos").empty() ? nullptr : &demos, c, args.str("out"),
                                     args.str("from"));
  report("train distance", result, c.batch_size);
  return 0;
}

}  // namespace

int train_command(const Argv& argv) {
  return dispatch("fist train",
                  {{"skills", "pretrain the skill model (encoder, decoder, inverse skill model)", train_skills_command},
                   {"distance", "train the contrastive distance (optionally with demo pairs)", train_distance_command}},
                  argv);
}

int finetune_command(const Argv& argv) {
  Args args("fist finetune --from DIR/model.pt --demos FILE --out DIR [options]",
            "Fine-tunes a pretrained skill model on the demos' windows with the full loss (the paper: all "
            "parameters, 50 epochs, batch 128). Settings start from the pretraining run's config.json beside "
            "--from (horizon, optimiser, learning rate, seed) when it is there.");
  args.required("from", "model.pt of a 'fist train skills' run")
      .required("demos", "demonstrations (D4RL or Minari HDF5)")
      .required("out", "output directory of the run")
      .option("params", "", "all (every parameter, the paper; default) or inverse (only q(z | s_t, s_t+H), as "
                            "the authors' maze configs)");
  declare_skill_options(args);
  if (!args.parse(argv)) return 0;

  const std::string from = args.str("from");
  SkillTrainingConfig c;
  const fs::path pretrain_config = fs::path(from).parent_path() / "config.json";
  if (fs::exists(pretrain_config))
    c = skill_training_config_from_json(read_text_file(pretrain_config.string()), pretrain_config.string(), c);
  c.progress = true;  // the pretraining run's --quiet is not this run's
  // Fine-tuning defaults (docs/design.md, Fine-tuning): 50 epochs over the demo windows, batch 128, no validation.
  c.batch_size = 128;
  c.epochs = 50;
  c.validation_fraction = 0.0;
  c.finetune = "all";
  const std::string file_text = apply_config_file(args, c);
  if (!file_text.empty() && file_sets(file_text, "steps") && !file_sets(file_text, "epochs")) c.epochs = 0;
  apply_skill_flags(args, c);
  if (args.given("params")) c.finetune = args.str("params");
  c.validate();

  const Dataset demos = load_data(args.str("demos"), args.number("split-jumps"), args);
  const auto result = train_skills(demos, c, args.str("out"), from);
  report("finetune", result, c.batch_size);
  return 0;
}

}  // namespace fist::cli
