// `fist kitchen ...`: the Kitchen's scripted expert and its data.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fist/cli/args.h"
#include "fist/cli/dataset_flags.h"
#include "fist/cli/commands.h"
#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/common/rng.h"
#include "fist/tasks/kitchen/kitchen_data.h"
#include "fist/data/hdf5_io.h"
#include "fist/tasks/kitchen/kitchen_dataset.h"
#include "fist/tasks/kitchen/kitchen.h"
#include "fist/tasks/kitchen/kitchen_render.h"
#include "fist/tasks/kitchen/kitchen_timeline.h"

namespace fist::cli {
namespace {

KitchenTask parse_task(const std::string& text) {
  // A paper task's number or name, or sub-tasks separated by commas.
  if (text.find(',') == std::string::npos) {
    try {
      return kitchen_paper_task(text).order;
    } catch (const Error&) {
    }
  }
  KitchenTask task;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) task.push_back(parse_kitchen_subtask(item));
  return task;
}

// The --model folder, checked here so that the error names the option (the environment variable
// is the default only).
std::string model_option(const Args& args) {
  namespace fs = std::filesystem;
  const std::string folder = args.str("model");
  if (!folder.empty() && !fs::is_regular_file(fs::path(folder) / KitchenModel::kModelFile))
    throw Error("--model " + folder + ": no " + KitchenModel::kModelFile +
                " there (expected a folder in D4RL's d4rl/kitchen/ layout)");
  return folder;
}

void expert_options(Args& args) {
  args.option("model", "", "Kitchen model folder in D4RL's d4rl/kitchen/ layout (default: $FIST_KITCHEN_MODEL_DIR)")
      .option("max-steps", "400", "an episode the expert has not finished by then is cut")
      .option("action-noise", "0.03", "N(0, sd^2) added to every action element")
      .option("speed-low", "0.7", "each episode's speed factor is drawn from [speed-low, speed-high]")
      .option("speed-high", "1.3", "")
      .option("retries", "2", "times a sub-task that did not complete is tried again")
      .option("start-noise", "0",
              "rad: each episode starts from D4RL's reset with every arm joint moved by up to this (0: the reset)");
}

KitchenEpisodeConfig episode_config(const Args& args) {
  KitchenEpisodeConfig c;
  c.model_folder = model_option(args);
  c.max_steps = static_cast<int>(args.integer("max-steps"));
  c.expert.action_noise = args.number("action-noise");
  c.expert.speed_low = args.number("speed-low");
  c.expert.speed_high = args.number("speed-high");
  c.expert.retries = static_cast<int>(args.integer("retries"));
  c.start_noise = args.number("start-noise");
  if (!(c.start_noise >= 0)) throw UsageError("--start-noise must be a number of rad >= 0, got " + args.str("start-noise"));
  if (c.expert.speed_low <= 0 || c.expert.speed_high < c.expert.speed_low)
    throw UsageError("--speed-low and --speed-high must satisfy 0 < low <= high");
  return c;
}

int expert_command(const Argv& argv) {
  Args args("fist kitchen expert [--task 1..4|NAME|a,b,c,d | --combinations] [options]",
            "Runs the scripted expert from D4RL's reset (or near it: --start-noise) and measures it: per sub-task success in the contexts "
            "the task creates, the whole task done in order, and the steps it took.");
  args.option("task", "1", "a paper task (1-4 or its name) or sub-tasks in order, comma separated")
      .flag("combinations", "run every one of the 24 data combinations instead of --task")
      .option("episodes", "100", "episodes per task")
      .option("seed", "0", "random seed (episode e of task k: derive_seed(derive_seed(seed, k), e))")
      .option("within", "280", "steps within which a task counts as done in time")
      .option("json", "", "write the results here (JSON)")
      .option("episodes-out", "", "also write the episodes to this HDF5 file in D4RL's kitchen layout (one task only)")
      .flag("quiet", "no progress line");
  expert_options(args);
  if (!args.parse(argv)) return 0;
  const std::string episodes_out = args.str("episodes-out");
  if (!episodes_out.empty() && args.is_set("combinations"))
    throw UsageError("--episodes-out writes one task's episodes; it cannot be combined with --combinations");
  const KitchenEpisodeConfig config = episode_config(args);
  std::vector<KitchenTask> tasks;
  if (args.is_set("combinations"))
    tasks = kitchen_combinations();
  else
    tasks.push_back(parse_task(args.str("task")));
  const int episodes = static_cast<int>(args.integer("episodes"));
  const int64_t within = args.integer("within");

  KitchenSubtaskTally tally;
  nlohmann::json results = nlohmann::json::array();
  std::printf("%-58s %9s %9s %11s %10s\n", "task", "episodes", "in order", "in time", "mean steps");
  for (size_t k = 0; k < tasks.size(); ++k) {
    Progress progress(kitchen_combination_name(tasks[k]), episodes, "episodes", !args.is_set("quiet"));
    const Dataset data = generate_kitchen_episodes(tasks[k], episodes, derive_seed(args.seed("seed"), k), config, &progress);
    progress.finish();
    if (!episodes_out.empty()) write_d4rl(episodes_out, data);
    const auto summaries = summarize_kitchen_episodes(data, "expert episodes");
    int64_t in_order = 0, in_time = 0, steps = 0;
    // Steps each sub-task took, counted from the completion of the one before it (from the start
    // for the first), over the episodes that completed the task in order.
    std::vector<double> split(tasks[k].size(), 0.0);
    int64_t split_episodes = 0;
    for (const auto& s : summaries) {
      if (s.completed.size() < tasks[k].size() ||
          !std::equal(tasks[k].begin(), tasks[k].end(), s.completed.begin()))
        continue;
      for (size_t i = 0; i < tasks[k].size(); ++i)
        split[i] += static_cast<double>(s.completed_at[i] - (i == 0 ? 0 : s.completed_at[i - 1]));
      ++split_episodes;
    }
    for (const auto& s : summaries) {
      // Done in order: the episode ends in a terminal; in time: the reward reached the task's
      // length within `within` steps.
      const bool terminal = data.terminals[static_cast<size_t>(s.begin + s.length - 1)] != 0;
      int64_t done_at = -1;
      for (int64_t r = s.begin; r < s.begin + s.length && done_at < 0; ++r)
        if (data.rewards[static_cast<size_t>(r)] >= static_cast<double>(tasks[k].size())) done_at = r - s.begin + 1;
      in_order += terminal ? 1 : 0;
      in_time += terminal && done_at >= 0 && done_at <= within ? 1 : 0;
      steps += done_at >= 0 ? done_at : s.length;
      tally.add(s, tasks[k]);
    }
    const double n = static_cast<double>(summaries.size());
    std::printf("%-58s %9zu %9.2f %11.2f %10.1f\n", kitchen_combination_name(tasks[k]).c_str(), summaries.size(),
                in_order / n, in_time / n, steps / n);
    nlohmann::json split_json = nlohmann::json::object();
    if (split_episodes > 0) {
      std::printf("  steps per sub-task (from the one before):");
      for (size_t i = 0; i < split.size(); ++i) {
        const double mean = split[i] / static_cast<double>(split_episodes);
        std::printf("%s %s %.1f", i == 0 ? "" : ",", kitchen_subtask(tasks[k][i]).name, mean);
        split_json[kitchen_subtask(tasks[k][i]).name] = mean;
      }
      std::printf("\n");
    }
    std::fflush(stdout);
    results.push_back({{"task", kitchen_combination_name(tasks[k])},
                       {"mean_steps_per_subtask", split_json},
                       {"episodes", summaries.size()},
                       {"completed_in_order", in_order / n},
                       {"completed_within", in_time / n},
                       {"within_steps", within},
                       {"mean_steps", steps / n}});
  }
  std::printf("\nper sub-task success in these contexts:\n");
  nlohmann::json per_subtask = nlohmann::json::object();
  for (const auto& spec : kitchen_subtasks()) {
    const size_t i = static_cast<size_t>(spec.id);
    if (!tally.tried[i]) continue;
    const double rate = static_cast<double>(tally.succeeded[i]) / tally.tried[i];
    std::printf("  %-14s %6.3f (%lld episodes)\n", spec.name, rate, static_cast<long long>(tally.tried[i]));
    per_subtask[spec.name] = {{"success", rate}, {"episodes", tally.tried[i]}};
  }
  if (!args.str("json").empty())
    write_text_atomically(args.str("json"), nlohmann::json{{"tasks", results}, {"subtasks", per_subtask}}.dump(2) + "\n");
  return 0;
}

int data_command(const Argv& argv) {
  Args args("fist kitchen data --out DIR [options]",
            "Generates the Kitchen data set with the scripted expert: the 24 four-sub-task combinations, "
            "pretraining sets without each paper task's excluded sub-task, and demonstrations of the paper's "
            "four tasks (from the reset, whatever --start-noise), in D4RL's kitchen layout. One shard per combination is kept when a run is killed; a "
            "rerun with the same settings makes only the missing ones.");
  args.required("out", "output folder")
      .option("episodes", "25", "episodes per combination")
      .option("demos", "10", "demonstrations per paper task")
      .option("seed", "0", "random seed")
      .option("workers", "2", "worker threads (one shard each at a time)")
      .flag("gzip", "compress the HDF5 arrays")
      .flag("quiet", "no progress line")
      .option("format", "d4rl",
              "kitchen_data, pretrain/task<k> and demos/task<k> as D4RL files (.h5) or minari (folders in Minari's layout)",
              "d4rl|minari");
  expert_options(args);
  if (!args.parse(argv)) return 0;
  KitchenDatasetConfig c;
  c.episode = episode_config(args);
  c.episodes_per_combination = static_cast<int>(args.integer("episodes"));
  c.demos = static_cast<int>(args.integer("demos"));
  c.seed = args.seed("seed");
  c.workers = static_cast<int>(args.integer("workers"));
  c.gzip = args.is_set("gzip");
  c.layout = write_options(args).layout;
  c.progress = !args.is_set("quiet");
  const KitchenDatasetSummary s = generate_kitchen_dataset(args.str("out"), c);
  std::printf("wrote %lld rows in %lld episodes to %s (%d shards made, %d kept) in %.1f s; summary in %s/summary.json\n",
              static_cast<long long>(s.rows), static_cast<long long>(s.episodes), args.str("out").c_str(),
              s.shards_made, s.shards_kept, s.seconds, args.str("out").c_str());
  return 0;
}

int timeline_command(const Argv& argv) {
  Args args("fist kitchen timeline FILE --out PNG [--episodes N] [--title T]",
            "Draws which sub-tasks each episode of a Kitchen-layout file completes, and when: one row per "
            "episode, a coloured segment per sub-task ending where it first counts as complete.");
  args.positional("FILE", "a D4RL kitchen-layout HDF5 file (observations N x 60, actions N x 9)")
      .required("out", "PNG to write (atomically)")
      .option("episodes", "60", "draw the first this many episodes")
      .option("title", "", "title (default: the file name)");
  if (!args.parse(argv)) return 0;
  const std::string path = args.str("FILE");
  ReadOptions read;
  read.load_infos = true;
  const Dataset data = read_dataset(path, read);
  check_kitchen_layout(data, path);
  KitchenTimelineOptions o;
  o.max_episodes = static_cast<int>(args.integer("episodes"));
  o.title = args.str("title").empty() ? path : args.str("title");
  const auto summaries = summarize_kitchen_episodes(data, path);
  render_kitchen_timeline_png(summaries, o, args.str("out"));
  std::printf("wrote %s (%zu of %zu episodes)\n", args.str("out").c_str(),
              std::min(summaries.size(), static_cast<size_t>(std::max(o.max_episodes, 1))), summaries.size());
  return 0;
}

int render_command(const Argv& argv) {
  Args args("fist kitchen render FILE --out PNG [--episode E] [--steps 0,60,120,180]",
            "Renders frames of one episode of a Kitchen-layout file with MuJoCo's renderer, offscreen in software "
            "(no display needed), side by side in one PNG. States come from infos/qpos, or from the observations' "
            "first 30 values (the noisy qpos) when the file has no infos/qpos.");
  args.positional("FILE", "a D4RL kitchen-layout HDF5 file")
      .required("out", "PNG to write (atomically)")
      .option("episode", "0", "episode number in the file")
      .option("steps", "0,60,120,180,240", "steps of the episode to draw (comma separated; past the end: its last row)")
      .option("model", "", "Kitchen model folder in D4RL's d4rl/kitchen/ layout (default: $FIST_KITCHEN_MODEL_DIR)")
      .option("size", "480", "width of each frame in pixels (height 3/4 of it)")
      .option("title", "", "title (default: the file and episode)");
  if (!args.parse(argv)) return 0;
  const std::string path = args.str("FILE");
  const Dataset data = read_dataset(path);
  check_kitchen_layout(data, path);
  const auto episodes = split_episodes(data);
  const int64_t e = args.integer("episode");
  if (e < 0 || e >= static_cast<int64_t>(episodes.size()))
    throw UsageError("--episode " + std::to_string(e) + ": " + path + " has " + std::to_string(episodes.size()) + " episodes");
  const Episode& episode = episodes[static_cast<size_t>(e)];
  const auto qpos = data.infos.find("qpos");
  const bool true_state = qpos != data.infos.end() && qpos->second.cols == Kitchen::kQpos;
  // Captions count the sub-tasks done by each frame from the states themselves: a file's reward
  // column may hold anything (an evaluation's trajectories hold zeros).
  KitchenEpisodeSummary summary;
  for (auto& s : summarize_kitchen_episodes(data, path))
    if (s.begin == episode.begin) summary = std::move(s);
  std::vector<KitchenFrame> frames;
  std::stringstream in(args.str("steps"));
  std::string item;
  while (std::getline(in, item, ',')) {
    int64_t step = 0;
    try {
      step = std::stoll(item);
    } catch (const std::exception&) {
      throw UsageError("--steps: '" + item + "' is not a step number (expected e.g. 0,60,120)");
    }
    if (step < 0) throw UsageError("--steps: " + item + " is negative");
    const int64_t row = std::min(episode.begin + step, episode.end - 1);
    KitchenFrame f;
    const double* q = true_state ? qpos->second.row(row) : data.observations.row(row);
    std::copy(q, q + Kitchen::kQpos, f.qpos.begin());
    const int64_t done = std::count_if(summary.completed_at.begin(), summary.completed_at.end(),
                                       [&](int64_t at) { return at <= row - episode.begin; });
    f.caption = "step " + std::to_string(row - episode.begin) + ", " + std::to_string(done) + " sub-task" +
                (done == 1 ? "" : "s") + " done";
    frames.push_back(f);
  }
  KitchenRenderOptions o;
  o.width = static_cast<int>(args.integer("size"));
  o.height = o.width * 3 / 4;
  o.title = args.str("title").empty() ? path + ", episode " + std::to_string(e) : args.str("title");
  render_kitchen_frames_png(std::make_shared<const KitchenModel>(model_option(args)), frames, o, args.str("out"));
  std::printf("wrote %s (%zu frames)\n", args.str("out").c_str(), frames.size());
  return 0;
}

}  // namespace

int kitchen_command(const Argv& argv) {
  return dispatch("fist kitchen",
                  {
                      {"expert", "run and measure the scripted expert", expert_command},
                      {"data", "generate the Kitchen data set, pretraining sets and demos", data_command},
                      {"timeline", "draw the sub-tasks each episode of a Kitchen file completes, to PNG", timeline_command},
                      {"render", "render frames of a Kitchen episode offscreen (MuJoCo, OSMesa) to PNG", render_command},
                  },
                  argv);
}

}  // namespace fist::cli
