#include "fist/experiments/experiment_spec.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"
#include "fist/common/json_object_reader.h"

namespace fist {
namespace {

using Json = nlohmann::ordered_json;

Json budget_json(const Budget& b) {
  Json j;
  j["name"] = b.name;
  j["transitions"] = b.transitions;
  j["data"] = b.data;
  j["skill_steps"] = b.skill_steps;
  j["distance_steps"] = b.distance_steps;
  j["finetune_epochs"] = b.finetune_epochs;
  j["finetune_lr_schedule"] = b.finetune_lr_schedule;
  j["distance_finetune_steps"] = b.distance_finetune_steps;
  j["eval_starts"] = b.eval_starts;
  j["eval_runs"] = b.eval_runs;
  j["max_steps"] = b.max_steps;
  j["data_options"] = Json::object();
  for (const auto& [name, value] : b.data_options) j["data_options"][name] = value;
  return j;
}

void read_budget(const Json& j, const std::string& source, Budget& b) {
  JsonObjectReader r(j, source, "budget.");
  r.string("name", b.name);
  r.integer("transitions", b.transitions);
  r.string("data", b.data);
  r.integer("skill_steps", b.skill_steps);
  r.integer("distance_steps", b.distance_steps);
  r.number("finetune_epochs", b.finetune_epochs);
  r.string("finetune_lr_schedule", b.finetune_lr_schedule);
  r.integer("distance_finetune_steps", b.distance_finetune_steps);
  r.integer("eval_starts", b.eval_starts);
  r.integer("eval_runs", b.eval_runs);
  r.integer("max_steps", b.max_steps);
  if (const Json* options = r.object("data_options")) {
    if (!options->is_object()) r.fail(r.quoted("data_options"), "must be an object of option names and values");
    b.data_options.clear();
    for (const auto& [name, value] : options->items()) {
      // A number; experiment files written before the options were typed hold its text.
      if (value.is_number()) {
        b.data_options[name] = value.get<double>();
      } else if (value.is_string()) {
        b.data_options[name] = parse_data_option({name, "", -HUGE_VAL}, value.get<std::string>(),
                                                 source + ": key 'budget.data_options." + name + "'");
      } else {
        r.fail("key 'budget.data_options." + name + "'", "must be a number, got " + value.dump());
      }
    }
  }
  r.finish();
}

}  // namespace

std::string experiment_json(const Task& task, const ReproductionOptions& o) {
  Json j;
  j["task"] = task.name();
  j["variant"] = o.variant;
  j["budget"] = budget_json(o.budget);
  j["work_dir"] = o.work_dir;
  j["seed"] = o.seed;
  j["threads"] = o.threads;
  j["finetune"] = o.finetune;
  j["finetune_epochs"] = o.finetune_epochs;
  j["progress"] = o.progress;
  j["methods"] = o.methods;
  j["seeds"] = o.seeds;
  j["seed_set"] = o.seed_set;
  j["demos_file"] = o.demos_file;
  j["jobs"] = o.jobs;
  return j.dump(2) + "\n";
}

ReproductionOptions experiment_from_json(const Task& task, const std::string& text, const std::string& source) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::exception& e) {
    throw Error(source + ": not JSON (" + e.what() + ")");
  }
  ReproductionOptions o;
  JsonObjectReader r(j, source, "");
  std::string name;
  r.string("task", name);
  if (name != task.name())
    throw Error(source + ": an experiment of task '" + name + "', not '" + task.name() + "'");
  r.string("variant", o.variant);
  if (const Json* budget = r.object("budget")) read_budget(*budget, source, o.budget);
  r.string("work_dir", o.work_dir);
  r.integer("seed", o.seed);
  r.integer("threads", o.threads);
  r.string("finetune", o.finetune);
  r.integer("finetune_epochs", o.finetune_epochs);
  r.boolean("progress", o.progress);
  if (const Json* methods = r.object("methods")) {
    if (!methods->is_array()) r.fail(r.quoted("methods"), "must be a list of method names");
    o.methods.clear();
    for (const auto& m : *methods) {
      if (!m.is_string()) r.fail(r.quoted("methods"), "must be a list of method names, got " + m.dump());
      o.methods.push_back(m.get<std::string>());
    }
  }
  r.integer("seeds", o.seeds);
  r.string("seed_set", o.seed_set);
  r.string("demos_file", o.demos_file);
  r.integer("jobs", o.jobs);
  r.finish();
  check_data_options(task, o.budget.data_options, source + ": key 'budget.data_options'");
  try {
    first_seed_of(o.seed_set, o.seed);
  } catch (const Error& e) {
    throw Error(source + ": key 'seed_set': " + e.what());
  }
  task.check_variant(o.variant);
  for (const auto& m : o.methods) find_method(task_method_list(task), m);
  return o;
}

}  // namespace fist
