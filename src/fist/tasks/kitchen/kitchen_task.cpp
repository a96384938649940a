#include "fist/tasks/kitchen/kitchen_task.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"
#include "fist/common/file_lock.h"
#include "fist/common/progress.h"
#include "fist/common/rng.h"
#include "fist/data/hdf5_io.h"
#include "fist/experiments/results.h"
#include "fist/experiments/stage_cache.h"
#include "fist/tasks/kitchen/kitchen.h"
#include "fist/tasks/kitchen/kitchen_data.h"
#include "fist/tasks/kitchen/kitchen_dataset.h"
#include "fist/tasks/kitchen/kitchen_scorer.h"
#include "fist/tasks/kitchen/kitchen_timeline.h"

namespace fist {

int kitchen_episodes_per_combination(const std::string& budget) {
  if (budget == "paper") return 25;
  if (budget == "quick") return 10;
  if (budget == "smoke") return 1;
  throw Error("unknown budget '" + budget + "' (expected quick, paper or smoke)");
}

namespace {

constexpr int kEpisodeSteps = 280;  // the authors' evaluation cap
// The perturbed protocol moves the arm's joints (the robot's first 7 qpos values) by up to this
// much from the reset; the fingers and the objects stay as they are.
constexpr double kPerturbedStartNoise = 0.25;

std::string format_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

// The value of flag --`flag`: a number of rad >= 0, or fist::Error naming the flag (the data
// options' check).
double parse_noise(const std::string& flag, const std::string& value) {
  return parse_data_option({flag, "", 0.0}, value, "--" + flag);
}

// The variants are task1 .. task4, the paper's order (kitchen_paper_tasks()).
size_t task_index(const std::string& variant) {
  const auto& paper = kitchen_paper_tasks();
  for (size_t t = 0; t < paper.size(); ++t)
    if (variant == "task" + std::to_string(t + 1)) return t;
  std::string known;
  for (size_t t = 0; t < paper.size(); ++t) known += (t ? ", task" : "task") + std::to_string(t + 1);
  throw UsageError("unknown Kitchen task '" + variant + "' (expected one of: " + known + ")");
}

class KitchenPipelineTask final : public Task {
 public:
  explicit KitchenPipelineTask(KitchenTaskConfig config) : config_(std::move(config)) {
    if (config_.demos < 1) throw Error("Kitchen task: demos must be >= 1, got " + std::to_string(config_.demos));
  }

  std::string name() const override { return config_.name; }
  std::string title() const override { return "Kitchen"; }
  std::string paper_table() const override {
    return "Table 5 (FIST, SPiRL, BC+FT), the pretraining and fine-tuning ablations and the look-up ablation";
  }
  std::string variant_kind() const override { return "task"; }
  std::vector<std::string> variants() const override {
    std::vector<std::string> v;
    for (size_t t = 0; t < kitchen_paper_tasks().size(); ++t) v.push_back("task" + std::to_string(t + 1));
    return v;
  }
  void check_variant(const std::string& variant) const override { task_index(variant); }
  // task1 .. task4, or what `fist kitchen expert --task` takes: 1 .. 4 or the task's name.
  std::string variant_named(const std::string& name) const override {
    const auto& paper = kitchen_paper_tasks();
    for (size_t t = 0; t < paper.size(); ++t)
      if (name == "task" + std::to_string(t + 1)) return name;
    for (size_t t = 0; t < paper.size(); ++t)
      if (&kitchen_paper_task(name) == &paper[t]) return "task" + std::to_string(t + 1);
    return name;  // not reached: kitchen_paper_task throws naming the known tasks
  }

  Budget budget(const std::string& name) const override {
    Budget b;
    b.name = name;
    b.max_steps = kEpisodeSteps;
    // Every fine-tuning's rate falls to 0 along a cosine: at a constant rate the last weights are
    // wherever the last full-rate steps left them, and fine-tuning seeds of one pretrained model
    // scored 0.3 to 3.9 of 4 (docs/design.md, Kitchen reproduction).
    b.finetune_lr_schedule = "cosine";
    // D4RL's one reset, ten episodes of it per seed, as the authors evaluate; and ten perturbed
    // starts, one episode each.
    b.eval_starts = 10;
    b.eval_runs = 10;
    const int episodes = kitchen_episodes_per_combination(name);
    // (About 230 rows an episode: the data stage's progress line counts them.)
    b.transitions = static_cast<int64_t>(episodes) * combinations(name) * 230;
    b.data = "offline data of " + std::to_string(episodes) + " expert episode" + (episodes == 1 ? "" : "s") + " of each of " +
             std::to_string(combinations(name)) + " sub-task combinations, less those that touch the task's excluded one";
    if (name == "paper") {
      // Three times the 20,000 steps and eight times the paper's 50 epochs: the sub-task only the
      // demos show needs the longer fine-tuning (docs/design.md, Kitchen reproduction).
      b.skill_steps = 60000;
      b.finetune_epochs = 400;
      b.distance_steps = 10000;
      b.distance_finetune_steps = 2000;
    } else if (name == "quick") {
      b.eval_starts = 5;  // five perturbed starts a seed, to keep the quick run short
      b.skill_steps = 3000;
      b.distance_steps = 3000;
      b.distance_finetune_steps = 500;
    } else {  // smoke: the pipeline end to end in seconds; results mean nothing
      b.skill_steps = 20;
      b.distance_steps = 20;
      b.distance_finetune_steps = 5;
      b.finetune_epochs = 1;
      b.eval_starts = 2;
      b.eval_runs = 2;
    }
    return b;
  }
  std::vector<std::string> budget_names() const override { return {"quick", "paper", "smoke"}; }

  SkillTrainingConfig skill_pretraining(const Budget& budget) const override {
    SkillTrainingConfig c = SkillTrainingConfig::kitchen_preset();
    c.model.with_state_prior = true;  // SPiRL's prior beside FIST's inverse model, as PointMaze's
    // Goal-BC, which takes this clip, diverges without one: its Gaussian's NLL (249 at the start)
    // turned NaN within 5 of RAdam's first, unscaled steps, even on the smoke data.
    c.grad_clip_norm = 10;
    c.steps = budget.skill_steps;
    return c;
  }
  DistanceTrainingConfig distance_pretraining(const Budget& budget) const override {
    DistanceTrainingConfig c;
    c.model = DistanceModelConfig::for_state_dim(Kitchen::kObservationSize);
    c.batch_size = 128;
    c.steps = budget.distance_steps;
    return c;
  }

  std::vector<DataOption> data_options() const override {
    return {{"data-start-noise", "rad: the offline data's episodes start from D4RL's reset with every arm joint moved by "
                                 "up to this (default 0: the reset); the demos start from the reset either way",
             0.0}};
  }
  std::string data_settings(const std::string& variant, const Budget& budget, uint64_t seed) const override {
    nlohmann::json s = nlohmann::json::parse(shared_data_settings(budget, seed));
    s["excluded"] = kitchen_subtask_name(kitchen_paper_tasks()[task_index(variant)].excluded);
    return s.dump();
  }
  // Every task's data comes from one data set per budget and seed, generated under `shared_dir`
  // shard by shard (a killed run keeps its finished shards), then filtered for the task.
  Dataset generate_data(const std::string& variant, const Budget& budget, uint64_t seed, Progress* progress,
                        const std::string& shared_dir) const override {
    const size_t t = task_index(variant);
    const std::string settings = shared_data_settings(budget, seed);
    const std::string dir = keyed_dir(shared_dir + "/kitchen_data", settings);
    {
      // The directory is named by the settings; summary.json is written last (atomically).
      // Other processes on this work directory (other tasks' runs, --jobs workers) and other
      // threads of this one make the shared data once: each FileLock opens the file anew, so
      // threads wait on each other as processes do.
      const bool show = !progress || progress->enabled();
      const FileLock file_lock(dir + ".lock", show ? "waiting for another process making the Kitchen data in " + dir : "");
      if (!std::filesystem::exists(dir + "/summary.json")) {
        KitchenDatasetConfig c = dataset_config(budget, seed);
        c.progress = !progress || progress->enabled();
        generate_kitchen_dataset(dir, c);
      }
    }
    Dataset data = read_dataset(dir + "/pretrain/task" + std::to_string(t + 1) + ".h5");
    if (progress) progress->update(data.size());
    return data;
  }
  std::string demo_settings(const std::string& variant, uint64_t seed) const override {
    const size_t t = task_index(variant);
    const KitchenEpisodeConfig e = episode_config();
    return nlohmann::json{{"generator", "kitchen-demos"},
                          {"version", kKitchenDataGeneratorVersion},
                          {"task", kitchen_paper_tasks()[t].name},
                          {"count", config_.demos},
                          {"seed", kitchen_demo_seed(seed, t)},
                          {"max_steps", e.max_steps},
                          {"model", model_folder()}}
        .dump();
  }
  // The same episodes as `fist kitchen data`'s demos/task<k>.h5 for the seed (when its demo count
  // is the same).
  Dataset generate_demos(const std::string& variant, uint64_t seed) const override {
    const size_t t = task_index(variant);
    return generate_kitchen_episodes(kitchen_paper_tasks()[t].order, config_.demos, kitchen_demo_seed(seed, t),
                                     episode_config());
  }
  void check_demos(const Dataset& demos, const std::string& source) const override {
    Task::check_demos(demos, source);
    check_kitchen_layout(demos, source);
  }

  std::vector<EvaluationProtocol> protocols() const override {
    char perturbed[400];
    std::snprintf(perturbed, sizeof perturbed,
                  "'perturbed starts' are D4RL's reset with each of the arm's 7 joints moved by up to +-%.2f rad "
                  "(uniform, drawn from the seed; fingers and objects as at the reset), each run once: the demos "
                  "all begin at the reset, so a policy that only replays them is tested away from their start "
                  "(beyond the paper).",
                  kPerturbedStartNoise);
    return {{"reset", "D4RL's reset",
             "'D4RL's reset': every episode starts from D4RL's fixed reset pose with its own observation noise, as "
             "the authors evaluate.",
             false},
            {"perturbed", "perturbed starts", perturbed, true, 1}};
  }
  std::vector<SceneOption> scene_options() const override {
    return {{"start-noise", "with --starts perturbed: the largest change of each arm joint from D4RL's reset, in "
                            "rad (default " + format_number(kPerturbedStartNoise) + ")"}};
  }
  EvaluationScene scene(const std::string& variant, const std::map<std::string, std::string>& options) const override {
    double start_noise = kPerturbedStartNoise;
    for (const auto& [key, value] : options) {
      if (key != "start-noise") throw Error("unknown Kitchen scene option '" + key + "' (expected start-noise)");
      start_noise = parse_noise(key, value);
    }
    const size_t t = task_index(variant);
    const KitchenTask order = kitchen_paper_tasks()[t].order;
    auto model = this->model();
    EvaluationScene s;
    s.environment = [model] { return std::unique_ptr<Environment>(std::make_unique<Kitchen>(model)); };
    s.scorer = [order] { return std::unique_ptr<EpisodeScorer>(std::make_unique<KitchenScorer>(order)); };
    // A step is about 10 ms of physics: the batch's episodes step on every core.
    s.env_threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    s.starts = [model, start_noise](const std::string& protocol, const Dataset&, int count, uint64_t seed) {
      if (protocol != "reset" && protocol != "perturbed")
        throw Error("unknown Kitchen protocol '" + protocol + "' (expected reset or perturbed)");
      if (protocol == "reset") return std::vector<std::vector<double>>{kitchen_reset_start()};
      if (count < 1) throw Error("Kitchen perturbed starts: at least 1 start, got " + std::to_string(count));
      std::vector<std::vector<double>> starts;
      Rng rng(derive_seed(seed, 0x7065727475726264ull));  // "perturbd"
      for (int k = 0; k < count; ++k) starts.push_back(kitchen_perturbed_start(*model, start_noise, rng));
      return starts;
    };
    s.render = [](const Dataset& demos, const Rollouts& rollouts, const std::string& title, const std::string& path) {
      // The sub-task timeline: the demos first, then every episode of the rollouts.
      std::vector<KitchenEpisodeSummary> rows = summarize_kitchen_episodes(demos, "demos");
      for (const auto& e : rollouts.episodes) {
        Dataset one;
        const int64_t S = rollouts.observation_size, n = static_cast<int64_t>(e.observations.size()) / S;
        one.observations = Array2D(n, S);
        std::copy(e.observations.begin(), e.observations.end(), one.observations.values.begin());
        one.actions = Array2D(n, KitchenModel::kRobotDofs);
        one.rewards.assign(static_cast<size_t>(n), 0.0);
        one.terminals.assign(static_cast<size_t>(n), 0);
        one.timeouts.assign(static_cast<size_t>(n), 0);
        if (n > 0) one.timeouts.back() = 1;
        for (auto summary : summarize_kitchen_episodes(one, "rollouts")) rows.push_back(std::move(summary));
      }
      KitchenTimelineOptions o;
      char full[256];
      std::snprintf(full, sizeof full, "%s: %zu demos, then %zu episodes (sub-tasks in order %.2f)", title.c_str(),
                    rows.size() - rollouts.episodes.size(), rollouts.episodes.size(),
                    rollouts.summary.metrics.empty() ? 0.0 : rollouts.summary.metrics.front().mean);
      o.title = full;
      render_kitchen_timeline_png(rows, o, path);
    };
    return s;
  }
  std::vector<MetricSpec> metrics() const override { return kitchen_metrics(4); }
  std::string chart_metric() const override { return "subtasks"; }
  int skill_reselect_every() const override { return 2; }

  std::vector<PaperNumber> paper_numbers() const override {
    const char* table5 = "Table 5";
    const char* ablation = "pretraining and fine-tuning ablation";
    const char* lookup = "look-up ablation";
    const double fist[4][2] = {{3.6, 0.16}, {2.3, 0.5}, {3.5, 0.3}, {4.0, 0.0}};
    const double spirl[4][2] = {{2.1, 0.48}, {2.3, 0.5}, {1.9, 0.09}, {3.3, 0.38}};
    const double bc[4][2] = {{0.0, -1}, {2.2, 0.28}, {1.3, 0.47}, {1.0, 0.32}};
    const double no_ft[4][2] = {{2.0, 0.0}, {0.0, 0.0}, {1.0, 0.0}, {2.0, 0.0}};
    const double no_pretrain[4][2] = {{0.5, 0.16}, {0.7, 0.15}, {0.0, 0.0}, {0.8, 0.13}};
    const double euclidean[4][2] = {{3.3, 0.15}, {2.8, 0.42}, {3.0, 0.32}, {1.3, 0.14}};
    const double closest[4][2] = {{0.0, 0.0}, {2.8, 0.44}, {0.0, 0.0}, {2.4, 0.51}};
    const double h_steps[4][2] = {{0.2, 0.13}, {0.0, 0.0}, {0.0, 0.0}, {1.5, 0.41}};
    std::vector<PaperNumber> n;
    const auto names = variants();
    for (size_t t = 0; t < names.size(); ++t) {
      n.push_back({names[t], "fist", "subtasks", fist[t][0], fist[t][1], table5});
      n.push_back({names[t], "spirl", "subtasks", spirl[t][0], spirl[t][1], table5});
      n.push_back({names[t], "bc", "subtasks", bc[t][0], bc[t][1], table5});
      n.push_back({names[t], "fist-no-ft", "subtasks", no_ft[t][0], no_ft[t][1], ablation});
      n.push_back({names[t], "fist-no-pretrain", "subtasks", no_pretrain[t][0], no_pretrain[t][1], ablation});
      n.push_back({names[t], "fist-euclidean", "subtasks", euclidean[t][0], euclidean[t][1], lookup});
      n.push_back({names[t], "spirl-closest", "subtasks", closest[t][0], closest[t][1], lookup});
      n.push_back({names[t], "spirl-h-steps", "subtasks", h_steps[t][0], h_steps[t][1], lookup});
    }
    n.push_back({names[0], "goal-bc", "subtasks", 0.0, -1, "appendix (Goal-BC)"});
    return n;
  }

 private:
  std::string model_folder() const {
    return config_.model_folder.empty() ? KitchenModel::default_folder() : config_.model_folder;
  }
  // Loaded on first use (about a second), so that listing the tasks needs no model.
  std::shared_ptr<const KitchenModel> model() const {
    std::lock_guard<std::mutex> lock(model_mutex_);
    if (!model_) model_ = std::make_shared<const KitchenModel>(model_folder());
    return model_;
  }
  int combinations(const std::string& budget) const {
    return budget == "smoke" ? config_.smoke_combinations : static_cast<int>(kitchen_combinations().size());
  }
  KitchenEpisodeConfig episode_config() const {
    KitchenEpisodeConfig e;
    e.model = model();
    return e;
  }
  KitchenDatasetConfig dataset_config(const Budget& budget, uint64_t seed) const {
    KitchenDatasetConfig c;
    c.episodes_per_combination = kitchen_episodes_per_combination(budget.name);
    c.combinations = budget.name == "smoke" ? config_.smoke_combinations : 0;
    c.demos = 0;  // the demos are their own stage
    c.seed = seed;
    c.workers = config_.data_workers > 0 ? config_.data_workers
                                         : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    c.episode = episode_config();
    c.episode.start_noise = data_start_noise(budget);
    return c;
  }
  // Checked where it came in (check_data_options).
  static double data_start_noise(const Budget& budget) {
    const auto it = budget.data_options.find("data-start-noise");
    return it == budget.data_options.end() ? 0.0 : it->second;
  }
  // What changes the shared data set (the expert's settings are its defaults, under the version).
  std::string shared_data_settings(const Budget& budget, uint64_t seed) const {
    nlohmann::json s{{"generator", "kitchen-data"},
                     {"version", kKitchenDataGeneratorVersion},
                     {"episodes_per_combination", kitchen_episodes_per_combination(budget.name)},
                     {"combinations", budget.name == "smoke" ? config_.smoke_combinations : 0},
                     {"seed", seed},
                     {"max_steps", KitchenEpisodeConfig().max_steps},
                     {"model", model_folder()}};
    // Only when set, so that the reset's data keeps its key.
    if (const double noise = data_start_noise(budget); noise > 0) s["start_noise"] = noise;
    return s.dump();
  }

  KitchenTaskConfig config_;
  mutable std::mutex model_mutex_;
  mutable std::shared_ptr<const KitchenModel> model_;
};

}  // namespace

std::unique_ptr<Task> make_kitchen_task(KitchenTaskConfig config) {
  return std::make_unique<KitchenPipelineTask>(std::move(config));
}

}  // namespace fist
