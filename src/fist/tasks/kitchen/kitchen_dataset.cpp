#include "fist/tasks/kitchen/kitchen_dataset.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/rng.h"
#include "fist/data/hdf5_io.h"
#include "fist/data/shard_generation.h"
#include "fist/tasks/kitchen/kitchen.h"

namespace fist {

namespace fs = std::filesystem;

namespace {

std::string two_digits(size_t i) {
  char b[24];
  std::snprintf(b, sizeof b, "%02zu", i);
  return b;
}

nlohmann::json settings_of(const KitchenDatasetConfig& c) {
  nlohmann::json s = {{"generator_version", kKitchenDataGeneratorVersion},
          {"episodes_per_combination", c.episodes_per_combination},
          {"combinations", c.combinations},
          {"seed", c.seed},
          {"max_steps", c.episode.max_steps},
          {"precision", c.episode.precision == Precision::Float32 ? "float32" : "float64"},
          {"expert",
           {{"speed_low", c.episode.expert.speed_low},
            {"speed_high", c.episode.expert.speed_high},
            {"jitter", c.episode.expert.jitter},
            {"pause_probability", c.episode.expert.pause_probability},
            {"pause_max", c.episode.expert.pause_max},
            {"action_noise", c.episode.expert.action_noise},
            {"retries", c.episode.expert.retries}}}};
  // Only when set, so that shards made before the setting existed still match.
  if (c.episode.start_noise > 0) s["start_noise"] = c.episode.start_noise;
  return s;
}

}  // namespace

uint64_t kitchen_demo_seed(uint64_t seed, size_t task) { return derive_seed(seed ^ 0x64656d6f73ull, task); }  // "demos"

KitchenDatasetSummary generate_kitchen_dataset(const std::string& dir, const KitchenDatasetConfig& config) {
  if (config.episodes_per_combination < 1) throw Error("Kitchen data: episodes per combination must be >= 1");
  if (config.workers < 1) throw Error("Kitchen data: workers must be >= 1");
  const int known = static_cast<int>(kitchen_combinations().size());
  if (config.combinations < 0 || config.combinations > known)
    throw Error("Kitchen data: combinations must lie in 0.." + std::to_string(known) + " (0: all), got " +
                std::to_string(config.combinations));
  const auto start = std::chrono::steady_clock::now();
  const std::vector<KitchenTask> combinations(
      kitchen_combinations().begin(), kitchen_combinations().begin() + (config.combinations > 0 ? config.combinations : known));
  KitchenEpisodeConfig episode_config = config.episode;
  if (!episode_config.model) episode_config.model = std::make_shared<const KitchenModel>(episode_config.model_folder);

  ShardPlan plan;
  plan.dir = dir;
  plan.settings_json = settings_of(config).dump();
  for (size_t c = 0; c < combinations.size(); ++c)
    plan.names.push_back(two_digits(c) + "-" + kitchen_combination_name(combinations[c]));
  plan.workers = config.workers;
  plan.gzip = config.gzip;
  plan.label = "Kitchen data";
  plan.progress = config.progress;
  plan.units.assign(combinations.size(), config.episodes_per_combination);
  const ShardRun run = generate_shards(plan, [&](size_t c, const std::function<void()>& count) {
    KitchenEpisodeConfig counted = episode_config;
    counted.on_episode = count;
    return generate_kitchen_episodes(combinations[c], config.episodes_per_combination, derive_seed(config.seed, c),
                                     counted);
  });
  KitchenDatasetSummary summary;
  summary.shards_kept = run.kept;
  summary.shards_made = run.made;
  const nlohmann::json settings = settings_of(config);
  const std::vector<std::string>& shard_paths = run.paths;

  // Merge, filter, demos.
  std::vector<Dataset> shards;
  for (const auto& p : shard_paths) shards.push_back(read_d4rl(p));
  const Dataset all = concatenate(shards);
  WriteOptions w;
  w.gzip = config.gzip;
  w.layout = config.layout;
  w.action_low.assign(KitchenModel::kRobotDofs, -1.0);  // Kitchen::action_range: actions are clipped to [-1, 1]
  w.action_high.assign(KitchenModel::kRobotDofs, 1.0);
  write_dataset(dataset_path(dir, "kitchen_data", config.layout), all, w);
  summary.rows = all.size();
  summary.episodes = static_cast<int64_t>(split_episodes(all).size());

  nlohmann::json json = {{"settings", settings}, {"rows", summary.rows}, {"episodes", summary.episodes}};
  const auto summaries = summarize_kitchen_episodes(all, "kitchen_data.h5");
  nlohmann::json per_combination = nlohmann::json::array();
  KitchenSubtaskTally tally;
  for (size_t c = 0; c < combinations.size(); ++c) {
    int64_t n = 0, complete = 0, length = 0;
    for (const auto& s : summaries) {
      if (s.combination != static_cast<int>(c)) continue;
      ++n;
      length += s.length;
      bool in_order = s.completed.size() >= combinations[c].size();
      for (size_t i = 0; i < combinations[c].size() && in_order; ++i) in_order = s.completed[i] == combinations[c][i];
      complete += in_order ? 1 : 0;
      tally.add(s, combinations[c]);
    }
    per_combination.push_back({{"combination", kitchen_combination_name(combinations[c])},
                               {"episodes", n},
                               {"completed_in_order", complete},
                               {"mean_length", n ? static_cast<double>(length) / n : 0.0}});
  }
  json["combinations"] = per_combination;
  nlohmann::json per_subtask = nlohmann::json::object();
  for (const auto& spec : kitchen_subtasks()) {
    const size_t k = static_cast<size_t>(spec.id);
    per_subtask[spec.name] = {{"episodes", tally.tried[k]},
                              {"success", tally.tried[k] ? static_cast<double>(tally.succeeded[k]) / tally.tried[k] : 0.0}};
  }
  json["subtask_success"] = per_subtask;

  nlohmann::json tasks = nlohmann::json::array();
  const auto& paper = kitchen_paper_tasks();
  // The demos start from the reset whatever the offline data's starts, as the pipeline's do.
  KitchenEpisodeConfig demo_config = episode_config;
  demo_config.start_noise = 0.0;
  for (size_t t = 0; t < paper.size(); ++t) {
    const std::string key = "task" + std::to_string(t + 1);
    const Dataset pretrain = drop_kitchen_subtasks(all, {paper[t].excluded}, "kitchen_data.h5");
    write_dataset(dataset_path((fs::path(dir) / "pretrain").string(), key, config.layout), pretrain, w);
    size_t demo_episodes = 0;
    if (config.demos > 0) {
      const Dataset demos = generate_kitchen_episodes(paper[t].order, config.demos, kitchen_demo_seed(config.seed, t),
                                                      demo_config);
      write_dataset(dataset_path((fs::path(dir) / "demos").string(), key, config.layout), demos, w);
      demo_episodes = split_episodes(demos).size();
    }
    tasks.push_back({{"task", paper[t].name},
                     {"excluded", kitchen_subtask_name(paper[t].excluded)},
                     {"pretrain_episodes", split_episodes(pretrain).size()},
                     {"pretrain_rows", pretrain.size()},
                     {"demos", demo_episodes}});
  }
  json["tasks"] = tasks;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  json["seconds"] = summary.seconds;
  json["shards_made"] = summary.shards_made;
  json["shards_kept"] = summary.shards_kept;
  summary.json = json.dump(2) + "\n";
  write_text_atomically((fs::path(dir) / "summary.json").string(), summary.json);
  return summary;
}

}  // namespace fist
