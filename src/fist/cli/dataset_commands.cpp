// `fist dataset ...`: inspecting D4RL / Minari dataset files.
#include <algorithm>
#include <cmath>
#include <map>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "fist/cli/args.h"
#include "fist/cli/dataset_flags.h"
#include "fist/cli/commands.h"
#include "fist/common/error.h"
#include "fist/data/dataset_summary.h"
#include "fist/data/hdf5_io.h"
#include "fist/tasks/kitchen/kitchen_data.h"

namespace fist::cli {
namespace {

std::string subtask_list(const KitchenTask& task) {
  std::string s;
  for (KitchenSubtask x : task) s += (s.empty() ? "" : ", ") + kitchen_subtask_name(x);
  return s.empty() ? "(none)" : s;
}

// Kitchen files (observations N x 60, actions N x 9): which sub-tasks each episode completes and
// in which order, by the completion test on the observation's qpos part.
nlohmann::json kitchen_section(const Dataset& data, const std::string& path, bool list_episodes, std::string& text) {
  const auto summaries = summarize_kitchen_episodes(data, path);
  std::map<KitchenTask, int64_t> by_order;
  std::vector<int64_t> per_subtask(kitchen_subtasks().size(), 0);
  nlohmann::json episodes = nlohmann::json::array();
  const auto& combinations = kitchen_combinations();
  text += "\nKitchen sub-tasks completed per episode (in the order first completed):\n";
  for (size_t i = 0; i < summaries.size(); ++i) {
    const auto& s = summaries[i];
    ++by_order[s.completed];
    for (KitchenSubtask x : s.completed) ++per_subtask[static_cast<size_t>(x)];
    nlohmann::json done = nlohmann::json::array();
    std::string line;
    for (size_t k = 0; k < s.completed.size(); ++k) {
      done.push_back({{"subtask", kitchen_subtask_name(s.completed[k])}, {"step", s.completed_at[k]}});
      line += (k ? ", " : "") + kitchen_subtask_name(s.completed[k]) + " @" + std::to_string(s.completed_at[k]);
    }
    const bool tagged = s.combination >= 0 && s.combination < static_cast<int>(combinations.size());
    const std::string combination = tagged ? kitchen_combination_name(combinations[static_cast<size_t>(s.combination)]) : "";
    episodes.push_back({{"begin", s.begin}, {"length", s.length}, {"combination", combination}, {"completed", done}});
    if (list_episodes) {
      char head[96];
      std::snprintf(head, sizeof head, "  episode %4zu (%lld steps)", i, static_cast<long long>(s.length));
      text += std::string(head) + (tagged ? " [" + combination + "]" : "") + ": " + (line.empty() ? "(none)" : line) + "\n";
    }
  }
  std::vector<std::pair<int64_t, KitchenTask>> orders;
  for (const auto& [order, n] : by_order) orders.push_back({n, order});
  std::sort(orders.begin(), orders.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [n, order] : orders) {
    char count[32];
    std::snprintf(count, sizeof count, "  %6lld  ", static_cast<long long>(n));
    text += count + subtask_list(order) + "\n";
  }
  text += "episodes completing each sub-task:";
  nlohmann::json subtasks = nlohmann::json::object();
  for (const auto& spec : kitchen_subtasks()) {
    text += std::string(" ") + spec.name + " " + std::to_string(per_subtask[static_cast<size_t>(spec.id)]) + ";";
    subtasks[spec.name] = per_subtask[static_cast<size_t>(spec.id)];
  }
  text += "\n";
  if (!list_episodes) text += "(--kitchen-episodes lists every episode)\n";
  return {{"episodes", episodes}, {"completing", subtasks}};
}

int dataset_info_command(const Argv& argv) {
  Args args("fist dataset info FILE [--split-jumps D] [--json] [--no-infos]",
            "Loads a D4RL or Minari HDF5 file and prints its size, episodes and per-dimension statistics.");
  args.positional("FILE", "a D4RL .hdf5 file, a Minari main_data.hdf5, or a Minari dataset directory")
      .option("split-jumps", "0",
              "also end an episode where consecutive (x, y) positions (the first two observation values) jump "
              "by more than this distance; 0 trusts the terminals/timeouts flags alone")
      .flag("json", "print a JSON object instead of text")
      .flag("no-infos", "do not load infos/* (faster; needed when infos hold non-numeric data)")
      .flag("kitchen-episodes", "Kitchen files: list every episode's completed sub-tasks (a count per order otherwise)");
  add_observation_keys_option(args);
  if (!args.parse(argv)) return 0;

  const double jump = args.number("split-jumps");
  if (!(jump >= 0) || !std::isfinite(jump))
    throw UsageError("option '--split-jumps' expects a distance >= 0, got '" + args.str("split-jumps") + "'");

  const std::string path = args.str("FILE");
  const Dataset data = read_dataset(path, read_options(args, !args.is_set("no-infos")));

  EpisodeSplitOptions split;
  split.position_jump = jump;
  const std::vector<Episode> episodes = split_episodes(data, split);

  // The Kitchen's layout (D4RL's kitchen files and ours): the sub-task summary too.
  const bool kitchen = data.observation_dim() == 60 && data.action_dim() == 9;
  std::string kitchen_text;
  nlohmann::json kitchen_json;
  if (kitchen) kitchen_json = kitchen_section(data, path, args.is_set("kitchen-episodes"), kitchen_text);
  if (args.is_set("json")) {
    nlohmann::json summary = dataset_summary_json(path, data, episodes);
    summary["split_jumps"] = jump;
    if (kitchen) summary["kitchen"] = kitchen_json;
    std::printf("%s\n", summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
  } else {
    std::fputs(describe_dataset(path, data, episodes).c_str(), stdout);
    if (jump > 0) std::printf("\n(episodes also split where (x, y) jumps by more than %g)\n", jump);
    std::fputs(kitchen_text.c_str(), stdout);
  }
  return 0;
}

}  // namespace

int dataset_command(const Argv& argv) {
  return dispatch("fist dataset",
                  {{"info", "print size, episodes and statistics of a D4RL / Minari file", dataset_info_command}},
                  argv);
}

}  // namespace fist::cli
