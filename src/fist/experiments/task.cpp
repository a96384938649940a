#include "fist/experiments/task.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"

namespace fist {

std::string budget_settings_json(const Budget& b) {
  nlohmann::json j{{"transitions", b.transitions},
                        {"skill_steps", b.skill_steps},
                        {"distance_steps", b.distance_steps},
                        {"finetune_epochs", b.finetune_epochs},
                        {"distance_finetune_steps", b.distance_finetune_steps},
                        {"eval_starts", b.eval_starts},
                        {"eval_runs", b.eval_runs},
                        {"max_steps", b.max_steps}};
  // Only when not constant, so that result files written before the setting existed still match.
  if (b.finetune_lr_schedule != "constant") j["finetune_lr_schedule"] = b.finetune_lr_schedule;
  if (!b.data_options.empty()) j["data_options"] = b.data_options;
  return j.dump();
}

Budget with_data_options(Budget budget, const std::map<std::string, std::string>& options) {
  for (const auto& [name, value] : options) {
    budget.data_options[name] = value;
    if (budget.data.empty()) budget.data = std::to_string(budget.transitions) + " offline transitions";
    budget.data += ", --" + name + " " + value;
  }
  return budget;
}

std::map<std::string, std::string> data_options_of_settings(const std::string& budget_settings) {
  if (budget_settings.empty()) return {};
  const auto j = nlohmann::json::parse(budget_settings);
  if (!j.contains("data_options")) return {};
  return j.at("data_options").get<std::map<std::string, std::string>>();
}

void Task::check_variant(const std::string& variant) const {
  const auto known = variants();
  if (std::find(known.begin(), known.end(), variant) != known.end()) return;
  std::string list;
  for (const auto& v : known) list += (list.empty() ? "" : ", ") + v;
  throw UsageError("unknown " + title() + " " + variant_kind() + " '" + variant + "' (expected one of: " + list + ")");
}

std::string Task::variant_named(const std::string& name) const {
  check_variant(name);
  return name;
}

void Task::check_demos(const Dataset& demos, const std::string& source) const {
  demos.validate(source);
  if (demos.size() == 0) throw Error(source + ": the demo file holds no rows");
}

std::vector<Method> task_method_list(const Task& task) {
  std::vector<Method> methods = generic_methods();
  for (auto& m : task.task_methods()) methods.push_back(std::move(m));
  return methods;
}

const Method& find_method(const std::vector<Method>& methods, const std::string& name) {
  std::string known;
  for (const auto& m : methods) {
    if (m.name == name) return m;
    known += (known.empty() ? "" : ", ") + m.name;
  }
  throw UsageError("unknown method '" + name + "' (expected one of: " + known + ", or all)");
}

std::vector<std::string> parse_method_list(const std::vector<Method>& methods, const std::string& list) {
  std::vector<std::string> names;
  if (list == "all") {
    for (const auto& m : methods) names.push_back(m.name);
    return names;
  }
  size_t begin = 0;
  while (begin <= list.size()) {
    const size_t end = std::min(list.find(',', begin), list.size());
    const std::string name = list.substr(begin, end - begin);
    if (name.empty()) throw UsageError("--methods: empty name in '" + list + "'");
    find_method(methods, name);  // checks it
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    begin = end + 1;
  }
  return names;
}

}  // namespace fist
