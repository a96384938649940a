// The task registry: one line per task (a task is one folder under tasks/, see experiments/task.h).
#include "fist/tasks/registry.h"

#include <memory>

#include "fist/common/error.h"
#include "fist/tasks/antmaze/antmaze_task.h"
#include "fist/tasks/kitchen/kitchen_task.h"
#include "fist/tasks/pointmaze/pointmaze_task.h"

namespace fist {

const std::vector<const Task*>& tasks() {
  static const std::vector<std::unique_ptr<Task>> owned = [] {
    std::vector<std::unique_ptr<Task>> t;
    t.push_back(make_pointmaze_task());
    t.push_back(make_antmaze_task());
    t.push_back(make_kitchen_task());
    return t;
  }();
  static const std::vector<const Task*> list = [] {
    std::vector<const Task*> l;
    for (const auto& t : owned) l.push_back(t.get());
    return l;
  }();
  return list;
}

const Task& find_task(const std::string& name) {
  std::string known;
  for (const Task* t : tasks()) {
    if (t->name() == name) return *t;
    known += (known.empty() ? "" : ", ") + t->name();
  }
  throw UsageError("unknown task '" + name + "' (expected one of: " + known + ")");
}

}  // namespace fist
