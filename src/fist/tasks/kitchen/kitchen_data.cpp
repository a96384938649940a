#include "fist/tasks/kitchen/kitchen_data.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/common/rng.h"
#include "fist/tasks/kitchen/kitchen.h"

namespace fist {

namespace {

using S = KitchenSubtask;

int combination_index(const KitchenTask& task) {
  const auto& all = kitchen_combinations();
  for (size_t i = 0; i < all.size(); ++i)
    if (all[i] == task) return static_cast<int>(i);
  return -1;
}

std::string snake(std::string name) {
  std::replace(name.begin(), name.end(), ' ', '_');
  return name;
}

}  // namespace

const std::vector<KitchenTask>& kitchen_combinations() {
  // Mostly starting with the microwave or the kettle, as the tele-operated data does; each
  // sub-task in 12-18 of them (docs/design.md, Kitchen data).
  static const std::vector<KitchenTask> all = {
      {S::Microwave, S::Kettle, S::TopBurner, S::LightSwitch},
      {S::Microwave, S::BottomBurner, S::LightSwitch, S::SlideCabinet},
      {S::Microwave, S::Kettle, S::SlideCabinet, S::HingeCabinet},
      {S::Microwave, S::Kettle, S::BottomBurner, S::LightSwitch},
      {S::Microwave, S::Kettle, S::BottomBurner, S::SlideCabinet},
      {S::Microwave, S::Kettle, S::LightSwitch, S::SlideCabinet},
      {S::Microwave, S::Kettle, S::TopBurner, S::HingeCabinet},
      {S::Microwave, S::BottomBurner, S::TopBurner, S::LightSwitch},
      {S::Microwave, S::BottomBurner, S::TopBurner, S::SlideCabinet},
      {S::Microwave, S::TopBurner, S::LightSwitch, S::SlideCabinet},
      {S::Microwave, S::LightSwitch, S::SlideCabinet, S::HingeCabinet},
      {S::Microwave, S::BottomBurner, S::SlideCabinet, S::HingeCabinet},
      {S::Kettle, S::BottomBurner, S::TopBurner, S::LightSwitch},
      {S::Kettle, S::BottomBurner, S::SlideCabinet, S::HingeCabinet},
      {S::Kettle, S::TopBurner, S::LightSwitch, S::SlideCabinet},
      {S::Kettle, S::BottomBurner, S::LightSwitch, S::HingeCabinet},
      {S::Kettle, S::TopBurner, S::SlideCabinet, S::HingeCabinet},
      {S::BottomBurner, S::TopBurner, S::LightSwitch, S::SlideCabinet},
      {S::BottomBurner, S::TopBurner, S::SlideCabinet, S::HingeCabinet},
      {S::TopBurner, S::LightSwitch, S::SlideCabinet, S::HingeCabinet},
      {S::Kettle, S::LightSwitch, S::SlideCabinet, S::HingeCabinet},
      {S::Microwave, S::TopBurner, S::SlideCabinet, S::HingeCabinet},
      {S::Kettle, S::BottomBurner, S::TopBurner, S::SlideCabinet},
      {S::BottomBurner, S::LightSwitch, S::SlideCabinet, S::HingeCabinet},
  };
  return all;
}

std::string kitchen_combination_name(const KitchenTask& task) {
  std::string name;
  for (S s : task) name += (name.empty() ? "" : "-") + snake(kitchen_subtask_name(s));
  return name;
}

const std::vector<KitchenPaperTask>& kitchen_paper_tasks() {
  static const std::vector<KitchenPaperTask> tasks = {
      {"microwave-kettle-top_burner-light_switch", {S::Microwave, S::Kettle, S::TopBurner, S::LightSwitch}, S::TopBurner},
      {"microwave-bottom_burner-light_switch-slide_cabinet",
       {S::Microwave, S::BottomBurner, S::LightSwitch, S::SlideCabinet},
       S::Microwave},
      {"microwave-kettle-slide_cabinet-hinge_cabinet", {S::Microwave, S::Kettle, S::SlideCabinet, S::HingeCabinet}, S::Kettle},
      {"microwave-kettle-slide_cabinet-hinge_cabinet(no slide)",
       {S::Microwave, S::Kettle, S::SlideCabinet, S::HingeCabinet},
       S::SlideCabinet},
  };
  return tasks;
}

const KitchenPaperTask& kitchen_paper_task(const std::string& name) {
  const auto& tasks = kitchen_paper_tasks();
  std::string known;
  for (size_t i = 0; i < tasks.size(); ++i) {
    if (name == tasks[i].name || name == std::to_string(i + 1) || name == "task" + std::to_string(i + 1))
      return tasks[i];
    known += (known.empty() ? "" : ", ") + std::to_string(i + 1) + " or task" + std::to_string(i + 1) + " (" +
             tasks[i].name + ")";
  }
  throw UsageError("unknown Kitchen task '" + name + "' (expected one of: " + known + ")");
}

Dataset generate_kitchen_episodes(const KitchenTask& task, int episodes, uint64_t seed,
                                  const KitchenEpisodeConfig& config, Progress* progress) {
  if (task.empty()) throw Error("Kitchen episodes: the task has no sub-tasks");
  if (episodes < 0) throw Error("Kitchen episodes: episodes must be >= 0, got " + std::to_string(episodes));
  if (config.max_steps < 1) throw Error("Kitchen episodes: max_steps must be >= 1");
  if (!(config.start_noise >= 0) || !std::isfinite(config.start_noise))
    throw Error("Kitchen episodes: start noise must be a number of rad >= 0, got " + std::to_string(config.start_noise));
  auto model = config.model ? config.model : std::make_shared<const KitchenModel>(config.model_folder);
  Kitchen env(model, kitchen_default_goal());
  KitchenExpert expert(model, config.expert);
  InOrderSubtasks reward(task);
  const double combination = combination_index(task);

  Dataset data;
  data.precision = config.precision;
  data.observations = Array2D(0, Kitchen::kObservationSize);
  data.actions = Array2D(0, Kitchen::kRobotDofs);
  data.infos["combination"] = Array2D(0, 1);
  data.infos["qpos"] = Array2D(0, Kitchen::kQpos);
  data.infos["qvel"] = Array2D(0, Kitchen::kQvel);
  const auto push_row = [](Array2D& a, const double* row) {
    a.values.insert(a.values.end(), row, row + a.cols);
    ++a.rows;
  };
  Array2D& combination_info = data.infos["combination"];
  Array2D& qpos_info = data.infos["qpos"];
  Array2D& qvel_info = data.infos["qvel"];

  double observation[Kitchen::kObservationSize], action[Kitchen::kRobotDofs];
  for (int e = 0; e < episodes; ++e) {
    const uint64_t episode_seed = derive_seed(seed, static_cast<uint64_t>(e));
    env.reset(episode_seed);
    if (config.start_noise > 0) {
      Rng start_rng(derive_seed(episode_seed, 2));
      const std::vector<double> start = kitchen_perturbed_start(*model, config.start_noise, start_rng);
      env.reset_to(start.data());
    }
    expert.begin(env, task, derive_seed(episode_seed, 1));
    reward.reset();
    // After the task is done the episode goes on while the expert backs away (at most
    // kAfterDone steps), so that the stored observations show the last sub-task completed; the
    // last row is the terminal.
    constexpr int kAfterDone = 8;
    int after_done = -1;
    for (int t = 0; t < config.max_steps; ++t) {
      env.observation(observation);
      push_row(data.observations, observation);
      push_row(qpos_info, env.qpos());
      push_row(qvel_info, env.qvel());
      push_row(combination_info, &combination);
      expert.act(env, action);
      push_row(data.actions, action);
      env.step(action);
      env.observation(observation);
      const int count = reward.update(observation);
      data.rewards.push_back(count);
      if (reward.done() && after_done < 0) after_done = 0;
      const bool end = after_done >= 0 && (after_done++ >= kAfterDone || expert.finished());
      const bool cut = after_done < 0 && (t + 1 == config.max_steps || expert.finished());
      const bool last = end || cut || t + 1 == config.max_steps;
      data.terminals.push_back(last && after_done >= 0 ? 1 : 0);
      data.timeouts.push_back(last && after_done < 0 ? 1 : 0);
      if (last) {
        add_final_observation(data, observation);  // the observation after the last step
        break;
      }
    }
    if (progress) progress->tick(e + 1);
    if (config.on_episode) config.on_episode();
  }
  return data;
}

std::vector<KitchenEpisodeSummary> summarize_kitchen_episodes(const Dataset& data, const std::string& source) {
  if (data.observation_dim() < kKitchenQposSize)
    throw Error(source + ": observations have " + std::to_string(data.observation_dim()) +
                " columns; a Kitchen file needs at least 30 (robot and object qpos first)");
  const auto it = data.infos.find("combination");
  const Array2D* combination = it == data.infos.end() ? nullptr : &it->second;
  std::vector<KitchenEpisodeSummary> out;
  for (const Episode& e : split_episodes(data)) {
    KitchenEpisodeSummary s;
    s.begin = e.begin;
    s.length = e.length();
    if (combination && combination->rows == data.size()) s.combination = static_cast<int>(combination->at(e.begin, 0));
    std::vector<bool> seen(kitchen_subtasks().size(), false);
    for (int64_t r = e.begin; r < e.end; ++r)
      for (const auto& spec : kitchen_subtasks()) {
        const size_t k = static_cast<size_t>(spec.id);
        if (!seen[k] && kitchen_subtask_complete(spec.id, data.observations.row(r))) {
          seen[k] = true;
          s.completed.push_back(spec.id);
          s.completed_at.push_back(r - e.begin);
        }
      }
    out.push_back(std::move(s));
  }
  return out;
}

Dataset drop_kitchen_subtasks(const Dataset& data, const std::vector<KitchenSubtask>& excluded,
                              const std::string& source) {
  const auto& all = kitchen_combinations();
  std::vector<Episode> kept;
  for (const KitchenEpisodeSummary& s : summarize_kitchen_episodes(data, source)) {
    const bool tagged = s.combination >= 0 && s.combination < static_cast<int>(all.size());
    const auto holds = [](const KitchenTask& t, KitchenSubtask x) { return std::find(t.begin(), t.end(), x) != t.end(); };
    const bool drop = std::any_of(excluded.begin(), excluded.end(), [&](KitchenSubtask x) {
      return holds(s.completed, x) || (tagged && holds(all[static_cast<size_t>(s.combination)], x));
    });
    if (!drop) kept.push_back({s.begin, s.begin + s.length});
  }
  return select_episodes(data, kept);
}

void KitchenSubtaskTally::add(const KitchenEpisodeSummary& summary, const KitchenTask& task) {
  for (KitchenSubtask x : task) {
    const size_t k = static_cast<size_t>(x);
    ++tried[k];
    if (std::find(summary.completed.begin(), summary.completed.end(), x) != summary.completed.end()) ++succeeded[k];
  }
}

void check_kitchen_layout(const Dataset& data, const std::string& source) {
  if (data.observation_dim() != Kitchen::kObservationSize)
    throw Error(source + ": observations are N x " + std::to_string(data.observation_dim()) +
                "; D4RL's kitchen layout has N x 60 (qpos 30, goal 30)");
  if (data.action_dim() != Kitchen::kRobotDofs)
    throw Error(source + ": actions are N x " + std::to_string(data.action_dim()) +
                "; D4RL's kitchen layout has N x 9 (7 arm joints, 2 fingers)");
}

}  // namespace fist
