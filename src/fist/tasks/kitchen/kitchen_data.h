#pragma once
// Kitchen data made by the scripted expert (docs/design.md, Kitchen data): the 24 four-sub-task
// combinations (as Relay Policy Learning's tele-operated data has), episodes in D4RL's kitchen
// layout tagged with their combination, pretraining sets that drop every combination holding an
// excluded sub-task, and demonstrations of the paper's four tasks.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fist/data/dataset.h"
#include "fist/tasks/kitchen/kitchen_expert.h"
#include "fist/tasks/kitchen/kitchen_subtasks.h"

namespace fist {

class KitchenModel;
class Progress;

// Bump when a change to the expert or the recorder changes the episodes they write.
constexpr int kKitchenDataGeneratorVersion = 4;

using KitchenTask = std::vector<KitchenSubtask>;

// The 24 ordered combinations; every sub-task is in at least 12 of them, and the paper's task
// orders (microwave-kettle-top burner-light switch, microwave-bottom burner-light switch-slide
// cabinet, microwave-kettle-slide cabinet-hinge cabinet) are the first three.
const std::vector<KitchenTask>& kitchen_combinations();
// "microwave-kettle-top_burner-light_switch": the combination's name, as RPL's file names list
// the sub-tasks.
std::string kitchen_combination_name(const KitchenTask& task);

// The paper's four tasks (docs/design.md, Kitchen): the order that is scored and the
// sub-task that pretraining excludes.
struct KitchenPaperTask {
  const char* name;  // "microwave-kettle-top_burner-light_switch"
  KitchenTask order;
  KitchenSubtask excluded;
};
const std::vector<KitchenPaperTask>& kitchen_paper_tasks();
// By name or 1-based number ("1" .. "4"); throws fist::Error listing them.
const KitchenPaperTask& kitchen_paper_task(const std::string& name);

struct KitchenEpisodeConfig {
  int max_steps = 400;  // an episode the expert has not finished by then is cut (a timeout)
  // rad: each episode starts from D4RL's reset with every arm joint moved by up to this
  // (kitchen_perturbed_start, its own stream of the episode's seed); 0: the reset itself.
  double start_noise = 0.0;
  KitchenExpertOptions expert;
  std::string model_folder;  // empty: FIST_KITCHEN_MODEL_DIR
  // A model already loaded (shared by worker threads; compiling takes about a second), used
  // instead of model_folder when set.
  std::shared_ptr<const KitchenModel> model;
  // Called after every episode (e.g. to count them across worker threads for a progress line).
  std::function<void()> on_episode;
  Precision precision = Precision::Float32;
};

// `episodes` expert episodes of `task` from D4RL's reset (moved by config.start_noise), episode e
// seeded with derive_seed(seed, e) for the observation noise, the start and the expert. Rows as D4RL's kitchen
// files: observations (60: noisy qpos, then D4RL's default goal block), actions (9), rewards (the
// task's sub-tasks done in order so far), terminals (the last row of an episode that completed
// the task, a few steps after the completing one), timeouts
// (the last row of an episode cut at max_steps), infos/combination (index into
// kitchen_combinations(), -1 for another task), infos/qpos and infos/qvel (the simulator's own).
Dataset generate_kitchen_episodes(const KitchenTask& task, int episodes, uint64_t seed,
                                  const KitchenEpisodeConfig& config = {}, Progress* progress = nullptr);

// Which sub-tasks an episode completes and in which order: the first row at which each becomes
// complete (by the completion test on the observation's qpos part), in the order they happened.
struct KitchenEpisodeSummary {
  int64_t begin = 0, length = 0;
  int combination = -1;  // infos/combination of its first row, -1 if absent
  std::vector<KitchenSubtask> completed;  // in the order first completed
  std::vector<int64_t> completed_at;      // rows from the episode's start
};
// Throws fist::Error naming `source` unless observations have at least 30 columns.
std::vector<KitchenEpisodeSummary> summarize_kitchen_episodes(const Dataset& data, const std::string& source);

// Per sub-task (indexed as kitchen_subtasks()), how many episodes had it in their task and how
// many of those completed it: adds episode `summary`, whose task was `task`.
struct KitchenSubtaskTally {
  std::vector<int64_t> tried = std::vector<int64_t>(kKitchenSubtaskCount, 0);
  std::vector<int64_t> succeeded = std::vector<int64_t>(kKitchenSubtaskCount, 0);
  void add(const KitchenEpisodeSummary& summary, const KitchenTask& task);
};

// The episodes that touch none of `excluded`: an episode is dropped when its combination
// (infos/combination, when present) holds one, as the paper filtered by file name, or when it
// completes one anyway (the arm can knock the kettle to its goal on the way to a knob).
Dataset drop_kitchen_subtasks(const Dataset& data, const std::vector<KitchenSubtask>& excluded,
                              const std::string& source);

// Checks a user's demo file in D4RL's kitchen layout: observations N x 60, actions N x 9 (throws
// fist::Error naming `source` and the key otherwise).
void check_kitchen_layout(const Dataset& data, const std::string& source);

}  // namespace fist
