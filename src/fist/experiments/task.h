#pragma once
// A task of the paper (PointMaze now; AntMaze and the Kitchen next) as the generic reproduction
// pipeline sees it. The task owns everything task-specific: its variants (PointMaze's regions),
// budgets, model presets, offline data and demo generators, evaluation protocols (which start
// states), metrics, the paper's numbers, methods of its own, a reference policy for scale and its
// pictures. The pipeline, the results and the report are written once for every task.
//
// Adding a task: one folder under tasks/<name>/ with a class implementing Task, and one line in
// tasks/registry.cpp.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fist/runtime/batch_policy.h"
#include "fist/data/dataset.h"
#include "fist/evaluation/episode_scorer.h"
#include "fist/evaluation/metric.h"
#include "fist/evaluation/rollout.h"
#include "fist/experiments/method.h"
#include "fist/training/training_config.h"

namespace fist {

class Progress;

// How much of everything a reproduction does; "quick", "paper" and "smoke" (seconds, for tests).
struct Budget {
  std::string name;
  int64_t transitions = 0;            // offline data
  std::string data;                   // the offline data in words, where a count of transitions says less ("" for that count)
  int64_t skill_steps = 0;            // skill pretraining steps
  int64_t distance_steps = 0;         // distance pretraining steps
  double finetune_epochs = 50;        // skill fine-tuning over the demos' windows
  std::string finetune_lr_schedule = "constant";  // of every fine-tuning over the demos: "constant" | "cosine"
  int64_t distance_finetune_steps = 0;
  int eval_starts = 50, eval_runs = 5;  // a drawn protocol's starts per evaluation seed; runs of each start
  int max_steps = 2000;               // episode cap
  // Values of the task's data options (Task::data_options) given to `fist reproduce`, checked
  // against the task's declaration where they came in (check_data_options); a setting left out
  // keeps the task's default. They reach data_settings and generate_data.
  std::map<std::string, double> data_options;
};

// The budget's numbers as one JSON object (the name and wording left out): what a result file
// records so that results of an earlier build's budget of the same name are not merged with this one's.
// Its data options, when any are given, are in it as "data_options".
std::string budget_settings_json(const Budget& budget);
// `budget` with these data options (flag name without "--", value) set, and named in its data text so
// that a results page says which data the methods were trained on.
Budget with_data_options(Budget budget, const std::map<std::string, double>& options);
// The data options recorded in budget_settings_json's text (none in files older than them; files
// before the options were typed hold each value as text, read as its number).
std::map<std::string, double> data_options_of_settings(const std::string& budget_settings);
// A data option's value as flags and pages write it: the shortest text that reads back as `value`.
std::string data_option_text(double value);

// A set of start states the task evaluates from ("random": drawn from the seed; "demos": the
// demonstrations' own first states).
struct EvaluationProtocol {
  std::string name;         // a key in result files and a --starts value
  std::string label;        // for tables: "random starts"
  std::string description;  // one sentence for the results page
  bool drawn = true;        // its starts are drawn from the evaluation seed (false: the same every seed)
  int runs = 0;             // runs of every start; 0: the budget's eval_runs
};

// Runs of every start of `protocol` under `budget`.
inline int protocol_runs(const EvaluationProtocol& protocol, const Budget& budget) {
  return protocol.runs > 0 ? protocol.runs : budget.eval_runs;
}

// One number of the paper: `value` (and its spread, when the paper gives one) of `metric` for
// `method` on `variant`. `source` names the table it comes from.
struct PaperNumber {
  std::string variant, method, metric;
  double value = 0;
  double spread = -1;  // < 0: the paper gives none
  std::string source;
};

// Where episodes of a variant run: the environment and scorer every episode gets, the start
// states of each protocol, a reference policy for scale and the rollouts' picture.
struct EvaluationScene {
  EnvironmentFactory environment;
  ScorerFactory scorer;
  // The start states of `protocol`; `count` is how many a drawn protocol draws, from `seed`.
  std::function<std::vector<std::vector<double>>(const std::string& protocol, const Dataset& demos, int count,
                                                 uint64_t seed)>
      starts;
  std::string reference_name;  // "" when the task has no reference policy
  std::function<std::unique_ptr<BatchPolicy>(int64_t max_batch)> reference;  // (PointMaze: the waypoint oracle)
  std::function<void(const Dataset& demos, const Rollouts& rollouts, const std::string& title, const std::string& path)>
      render;
  // Threads that step the batch's environments (RolloutConfig::env_threads): more than 1 where a
  // step is costly enough to pay for the threads (the Kitchen).
  int env_threads = 1;
};

struct SceneOption {
  std::string name, help;
};

// A setting of the offline data that `fist reproduce <task>` offers as a flag (the Kitchen's
// --data-start-noise): a finite number of at least `min`.
struct DataOption {
  std::string name, help;  // the flag, without "--"
  double min = 0;
};

struct VariantResult;  // experiments/results.h

class Task {
 public:
  virtual ~Task() = default;

  virtual std::string name() const = 0;         // the command word: fist reproduce <name>
  virtual std::string title() const = 0;        // for pages: "PointMaze"
  virtual std::string paper_table() const = 0;  // where the paper reports it: "Table 4"
  // What a variant is called (PointMaze "region") and the variants, in report order.
  virtual std::string variant_kind() const = 0;
  virtual std::vector<std::string> variants() const = 0;
  // Throws fist::Error naming the variant and the known ones when it is not one.
  virtual void check_variant(const std::string& variant) const;
  // The variant a user's name for it means (the Kitchen: "1", "task1" and the task's sub-tasks all
  // name task1), checked as check_variant does. The default takes the names of variants() only.
  virtual std::string variant_named(const std::string& name) const;

  virtual Budget budget(const std::string& name) const = 0;
  virtual std::vector<std::string> budget_names() const = 0;

  // Model presets and the pretraining settings of a budget (steps, seeds and threads are the
  // pipeline's; model shapes, batch sizes and windows the task's).
  virtual SkillTrainingConfig skill_pretraining(const Budget& budget) const = 0;
  virtual DistanceTrainingConfig distance_pretraining(const Budget& budget) const = 0;

  // The offline data of a variant and the demos. `*_settings` is JSON text holding every setting
  // that changes the generated file, the generator's version among them: the stage cache's key.
  virtual std::string data_settings(const std::string& variant, const Budget& budget, uint64_t seed) const = 0;
  // `shared_dir` is a directory the task may keep resumable work in, shared by every variant of
  // the budget (the Kitchen generates one data set for its four tasks there, shard by shard).
  virtual Dataset generate_data(const std::string& variant, const Budget& budget, uint64_t seed,
                                Progress* progress, const std::string& shared_dir) const = 0;
  // Settings of the offline data that `fist reproduce <task>` offers as flags (the Kitchen:
  // --data-start-noise), read from Budget::data_options; none by default.
  virtual std::vector<DataOption> data_options() const { return {}; }
  virtual std::string demo_settings(const std::string& variant, uint64_t seed) const = 0;
  virtual Dataset generate_demos(const std::string& variant, uint64_t seed) const = 0;

  // Evaluation: protocols (the first is the main one) and the scene a variant is evaluated in.
  virtual std::vector<EvaluationProtocol> protocols() const = 0;
  // Settings of the scene that `fist evaluate <task>` offers as flags (PointMaze: --layout,
  // --target); an empty value keeps the variant's own.
  virtual std::vector<SceneOption> scene_options() const { return {}; }
  virtual EvaluationScene scene(const std::string& variant,
                                const std::map<std::string, std::string>& options = {}) const = 0;
  virtual std::vector<MetricSpec> metrics() const = 0;
  // The metric the report's bar chart shows (normalised as the paper's figure), and the protocol
  // the report compares with the paper's numbers by default.
  virtual std::string chart_metric() const = 0;
  // The metric that is 1 for a successful episode and 0 otherwise ("" when the task has none): a
  // start is solved when it succeeds in every run, and the rollouts' pictures mark the others.
  virtual std::string success_metric() const { return ""; }
  virtual std::string report_protocol() const { return protocols().front().name; }

  virtual std::vector<PaperNumber> paper_numbers() const = 0;

  // Steps between FIST's skill re-selections as the authors evaluate the task (the Kitchen: 2).
  virtual int skill_reselect_every() const { return 1; }
  // Checks a user's demo file (`fist reproduce --demos FILE`) for this task: throws fist::Error
  // naming `source` and what is wrong (the default checks the dataset's own consistency).
  virtual void check_demos(const Dataset& demos, const std::string& source) const;

  // Methods only this task has (e.g. PointMaze's waypoint-oracle look-ahead), after the generic ones.
  virtual std::vector<Method> task_methods() const { return {}; }

  // Task-specific lines for the results page's "Against the paper" section (markdown list items).
  virtual std::string paper_checks(const std::vector<VariantResult>& /*results*/) const { return ""; }
};

// Every method `task` offers: the generic ones (experiments/methods/), then the task's own.
std::vector<Method> task_method_list(const Task& task);
const Method& find_method(const std::vector<Method>& methods, const std::string& name);
// "fist,spirl" -> those names, checked; "all" -> every method of the list.
std::vector<std::string> parse_method_list(const std::vector<Method>& methods, const std::string& list);

// `text` (a flag's or a file's value, named by `where`) as `option`'s value; throws fist::Error
// naming `where`, the value and what was expected when it is not a finite number >= option.min.
double parse_data_option(const DataOption& option, const std::string& text, const std::string& where);
// Throws fist::Error naming `where` when `options` holds a name `task` does not declare (listing
// those it does) or a value out of its range: the one check of data options, made where they come in.
void check_data_options(const Task& task, const std::map<std::string, double>& options, const std::string& where);

}  // namespace fist
