#include "fist/tasks/kitchen/kitchen_subtasks.h"

#include <algorithm>
#include <cmath>

#include "fist/common/error.h"

namespace fist {

const std::vector<KitchenSubtaskSpec>& kitchen_subtasks() {
  // Indices into the qpos part of the observation, goals and handle sites (docs/design.md, Kitchen
  // (planned)). The kettle's seven are its free joint: position, then quaternion (w, x, y, z).
  static const std::vector<KitchenSubtaskSpec> specs = {
      {KitchenSubtask::BottomBurner, "bottom burner", 11, 2, {-0.88, -0.01}, "knob2_site"},
      {KitchenSubtask::TopBurner, "top burner", 15, 2, {-0.92, -0.01}, "knob4_site"},
      {KitchenSubtask::LightSwitch, "light switch", 17, 2, {-0.69, -0.05}, "light_site"},
      {KitchenSubtask::SlideCabinet, "slide cabinet", 19, 1, {0.37}, "slide_site"},
      {KitchenSubtask::HingeCabinet, "hinge cabinet", 20, 2, {0.0, 1.45}, "hinge_site2"},
      {KitchenSubtask::Microwave, "microwave", 22, 1, {-0.75}, "microhandle_site"},
      {KitchenSubtask::Kettle, "kettle", 23, 7, {-0.23, 0.75, 1.62, 0.99, 0.0, 0.0, -0.06}, "kettle_site"},
  };
  return specs;
}

const KitchenSubtaskSpec& kitchen_subtask(KitchenSubtask id) {
  return kitchen_subtasks()[static_cast<size_t>(id)];
}

KitchenSubtask parse_kitchen_subtask(const std::string& name) {
  std::string n = name;
  std::replace(n.begin(), n.end(), '-', ' ');
  std::replace(n.begin(), n.end(), '_', ' ');
  std::string known;
  for (const auto& s : kitchen_subtasks()) {
    if (n == s.name) return s.id;
    known += (known.empty() ? "" : ", ") + std::string(s.name);
  }
  throw Error("unknown Kitchen sub-task '" + name + "' (expected one of: " + known + ")");
}

std::string kitchen_subtask_name(KitchenSubtask id) { return kitchen_subtask(id).name; }

std::string kitchen_task_name(const std::vector<KitchenSubtask>& task) {
  std::string s;
  for (KitchenSubtask t : task) s += (s.empty() ? "" : ", ") + kitchen_subtask_name(t);
  return s;
}

std::vector<KitchenSubtask> kitchen_default_goal() {
  return {KitchenSubtask::Microwave, KitchenSubtask::Kettle, KitchenSubtask::BottomBurner, KitchenSubtask::LightSwitch};
}

std::array<double, kKitchenQposSize> kitchen_goal_block(const std::vector<KitchenSubtask>& subtasks) {
  std::array<double, kKitchenQposSize> goal{};
  for (KitchenSubtask id : subtasks) {
    const auto& s = kitchen_subtask(id);
    for (int k = 0; k < s.count; ++k) goal[static_cast<size_t>(s.first + k)] = s.goal[static_cast<size_t>(k)];
  }
  return goal;
}

double kitchen_subtask_distance(KitchenSubtask id, const double* qpos) {
  const auto& s = kitchen_subtask(id);
  double sum = 0;
  for (int k = 0; k < s.count; ++k) {
    const double d = qpos[s.first + k] - s.goal[static_cast<size_t>(k)];
    sum += d * d;
  }
  return std::sqrt(sum);
}

bool kitchen_subtask_complete(KitchenSubtask id, const double* qpos) {
  return kitchen_subtask_distance(id, qpos) < kKitchenCompletionRadius;
}

InOrderSubtasks::InOrderSubtasks(std::vector<KitchenSubtask> task) : task_(std::move(task)) {
  if (task_.empty()) throw Error("a Kitchen task needs at least one sub-task");
  for (size_t i = 0; i < task_.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (task_[i] == task_[j])
        throw Error("Kitchen task '" + kitchen_task_name(task_) + "' lists '" + kitchen_subtask_name(task_[i]) +
                    "' twice");
}

int InOrderSubtasks::update(const double* qpos) {
  while (!done() && kitchen_subtask_complete(task_[static_cast<size_t>(count_)], qpos)) ++count_;
  return count_;
}

}  // namespace fist
