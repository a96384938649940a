#pragma once
// The Kitchen's seven sub-tasks (docs/design.md, Kitchen (planned)): which elements of the 30-d
// qpos part of the observation each one watches, its goal there, the handle site an expert reaches
// for, the completion test, the goal block of the observation, and the reward that counts
// sub-tasks in the task's order.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace fist {

enum class KitchenSubtask { BottomBurner, TopBurner, LightSwitch, SlideCabinet, HingeCabinet, Microwave, Kettle };

struct KitchenSubtaskSpec {
  KitchenSubtask id;
  const char* name;  // D4RL's element name: "bottom burner", "microwave", ...
  // The watched elements are contiguous: qpos-part indices first .. first + count - 1.
  int first;
  int count;
  std::array<double, 7> goal;  // the first `count` values are used
  const char* handle_site;     // the model's site at the handle, knob or kettle
};

// Within this distance (L2 over the sub-task's elements, strictly less) of the goal is complete.
constexpr double kKitchenCompletionRadius = 0.3;
// An evaluation episode: at most this many control steps; done when every sub-task has counted.
constexpr int kKitchenEpisodeSteps = 280;
constexpr int kKitchenQposSize = 30;
constexpr size_t kKitchenSubtaskCount = 7;  // the observation's qpos part (9 robot + 21 object)

// All seven, in D4RL's element order.
const std::vector<KitchenSubtaskSpec>& kitchen_subtasks();
const KitchenSubtaskSpec& kitchen_subtask(KitchenSubtask id);
// By D4RL's name ("light switch"; '-' or '_' may stand for the space); throws fist::Error listing the names.
KitchenSubtask parse_kitchen_subtask(const std::string& name);
std::string kitchen_subtask_name(KitchenSubtask id);
// "microwave, kettle, ..." (for messages and settings keys).
std::string kitchen_task_name(const std::vector<KitchenSubtask>& task);

// The goal D4RL's recorded data carries in every row: microwave, kettle, bottom burner, light switch.
std::vector<KitchenSubtask> kitchen_default_goal();
// The observation's goal block (30 values): zero except each listed sub-task's goal at its indices.
std::array<double, kKitchenQposSize> kitchen_goal_block(const std::vector<KitchenSubtask>& subtasks);

// L2 distance of `qpos` (the observation's first 30 values) to the sub-task's goal, over its elements.
double kitchen_subtask_distance(KitchenSubtask id, const double* qpos);
bool kitchen_subtask_complete(KitchenSubtask id, const double* qpos);

// The reward of the authors' evaluation: sub-tasks count in the task's order. After each
// observation the next uncounted sub-task counts if it is complete, then the one after it, and so
// on; a sub-task completed before its turn counts when its turn comes if it is still complete then.
class InOrderSubtasks {
 public:
  // `task`: the sub-tasks in order, each at most once, at least one; throws fist::Error otherwise.
  explicit InOrderSubtasks(std::vector<KitchenSubtask> task);
  void reset() { count_ = 0; }
  // Counts on with `qpos` (the observation's first 30 values); returns the count so far.
  int update(const double* qpos);
  int count() const { return count_; }
  bool done() const { return count_ == static_cast<int>(task_.size()); }
  const std::vector<KitchenSubtask>& task() const { return task_; }

 private:
  std::vector<KitchenSubtask> task_;
  int count_ = 0;
};

}  // namespace fist
