#include "fist/experiments/task.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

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

std::string data_option_text(double value) {
  char text[32];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(text, sizeof text, "%.*g", precision, value);
    if (std::strtod(text, nullptr) == value) break;
  }
  return text;
}

Budget with_data_options(Budget budget, const std::map<std::string, double>& options) {
  for (const auto& [name, value] : options) {
    budget.data_options[name] = value;
    if (budget.data.empty()) budget.data = std::to_string(budget.transitions) + " offline transitions";
    budget.data += ", --" + name + " " + data_option_text(value);
  }
  return budget;
}

std::map<std::string, double> data_options_of_settings(const std::string& budget_settings) {
  if (budget_settings.empty()) return {};
  const auto j = nlohmann::json::parse(budget_settings);
  if (!j.contains("data_options")) return {};
  std::map<std::string, double> options;
  for (const auto& [name, value] : j.at("data_options").items()) {
    if (value.is_number()) {
      options[name] = value.get<double>();
      continue;
    }
    const std::string text = value.is_string() ? value.get<std::string>() : value.dump();
    char* end = nullptr;
    const double number = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0')
      throw Error("budget_settings: data option '" + name + "' must be a number, got " + value.dump());
    options[name] = number;
  }
  return options;
}

double parse_data_option(const DataOption& option, const std::string& text, const std::string& where) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(value) || !(value >= option.min))
    throw Error(where + " must be a number >= " + data_option_text(option.min) + ", got '" + text + "'");
  return value;
}

void check_data_options(const Task& task, const std::map<std::string, double>& options, const std::string& where) {
  const auto declared = task.data_options();
  for (const auto& [name, value] : options) {
    const auto it = std::find_if(declared.begin(), declared.end(), [&](const DataOption& o) { return o.name == name; });
    if (it == declared.end()) {
      std::string known;
      for (const auto& o : declared) known += (known.empty() ? "" : ", ") + o.name;
      throw Error(where + ": unknown " + task.title() + " data option '" + name + "' (" +
                  (known.empty() ? std::string("the task has none") : "expected " + known) + ")");
    }
    if (!std::isfinite(value) || !(value >= it->min))
      throw Error(where + ": data option '" + name + "' must be a number >= " + data_option_text(it->min) + ", got " +
                  data_option_text(value));
  }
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
