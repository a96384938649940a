#include "fist/experiments/experiment_spec.h"

#include <gtest/gtest.h>

#include "fist/common/error.h"
#include "fist/tasks/kitchen/kitchen_task.h"
#include "fist/tasks/pointmaze/pointmaze_task.h"

namespace fist {
namespace {

std::string error_of(const Task& task, const std::string& json) {
  try {
    experiment_from_json(task, json, "e.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

// Every setting that decides a reproduction's results survives JSON and back: the budget's numbers
// and data options too, so that a worker of --jobs runs exactly its parent's experiment.
TEST(ExperimentSpec, RoundTripsEverySettingThatDecidesTheResults) {
  const auto task = make_kitchen_task();  // the task with a data option (its model is not read)
  ReproductionOptions o;
  o.variant = "task2";
  o.budget = with_data_options(task->budget("smoke"), {{"data-start-noise", 0.25}});
  o.budget.eval_starts = 7;
  o.budget.finetune_lr_schedule = "cosine";
  o.work_dir = "runs/x/smoke";
  o.seed = 12;
  o.threads = 2;
  o.finetune = "inverse";
  o.finetune_epochs = 20;
  o.progress = false;
  o.methods = {"fist", "bc", "fist-anywhere"};
  o.seeds = 5;
  o.seed_set = "heldout";
  o.demos_file = "my_demos.h5";
  o.jobs = 3;
  const std::string text = experiment_json(*task, o);
  const ReproductionOptions back = experiment_from_json(*task, text, "e.json");
  EXPECT_EQ(experiment_json(*task, back), text);
  EXPECT_EQ(budget_settings_json(back.budget), budget_settings_json(o.budget));
  EXPECT_EQ(back.budget.data, o.budget.data);
  EXPECT_EQ(back.methods, o.methods);
  EXPECT_EQ(back.seed, 12u);
  EXPECT_EQ(back.seed_set, "heldout");
  EXPECT_EQ(back.demos_file, "my_demos.h5");
}

TEST(ExperimentSpec, BadFilesAreNamedByFileAndKey) {
  const auto task = make_pointmaze_task();
  EXPECT_NE(error_of(*task, R"({"task": "kitchen"})").find("e.json: an experiment of task 'kitchen', not 'pointmaze'"),
            std::string::npos);
  EXPECT_NE(error_of(*task, R"({"task": "pointmaze", "variant": "left", "sedes": 3})").find("e.json: unknown key 'sedes'"),
            std::string::npos);
  EXPECT_NE(error_of(*task, R"({"task": "pointmaze", "variant": "left", "budget": {"max_step": 3}})")
                .find("e.json: unknown key 'budget.max_step'"),
            std::string::npos);
  EXPECT_NE(error_of(*task, R"({"task": "pointmaze", "variant": "left", "seeds": "3"})")
                .find("e.json: key 'seeds' must be an integer"),
            std::string::npos);
  EXPECT_NE(error_of(*task, R"({"task": "pointmaze", "variant": "left", "methods": ["fist", "nosuch"]})")
                .find("unknown method 'nosuch'"),
            std::string::npos);
  EXPECT_NE(error_of(*task, R"({"task": "pointmaze", "variant": "middle"})").find("middle"), std::string::npos);
  EXPECT_NE(error_of(*task, R"({"task": "pointmaze", "variant": "left", "seed_set": "test"})")
                .find("e.json: key 'seed_set': unknown seed set 'test' (expected dev or heldout)"),
            std::string::npos);
}

// Data options are numbers, checked against the task's declaration when the file is read; a file
// written before they were typed (the value's text) reads as the same number.
TEST(ExperimentSpec, DataOptionsAreTheTasksNumbersCheckedOnReading) {
  const auto kitchen = make_kitchen_task();
  const auto with = [](const std::string& options) {
    return R"({"task": "kitchen", "variant": "task1", "budget": {"data_options": )" + options + "}}";
  };
  EXPECT_EQ(experiment_from_json(*kitchen, with(R"({"data-start-noise": 0.25})"), "e.json").budget.data_options,
            (std::map<std::string, double>{{"data-start-noise", 0.25}}));
  EXPECT_EQ(experiment_from_json(*kitchen, with(R"({"data-start-noise": "0.25"})"), "e.json").budget.data_options,
            (std::map<std::string, double>{{"data-start-noise", 0.25}}));
  const auto error = [&](const Task& task, const std::string& text) {
    try {
      experiment_from_json(task, text, "e.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string unknown = error(*kitchen, with(R"({"start-noise": 0.1})"));
  EXPECT_NE(unknown.find("e.json"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("'start-noise' (expected data-start-noise)"), std::string::npos) << unknown;
  const std::string negative = error(*kitchen, with(R"({"data-start-noise": -0.1})"));
  EXPECT_NE(negative.find("'data-start-noise' must be a number >= 0, got -0.1"), std::string::npos) << negative;
  const std::string text = error(*kitchen, with(R"({"data-start-noise": "lots"})"));
  EXPECT_NE(text.find("budget.data_options.data-start-noise' must be a number"), std::string::npos) << text;
  const std::string none = error(*make_pointmaze_task(), R"({"task": "pointmaze", "variant": "left", "budget": {"data_options": {"data-noise": 1}}})");
  EXPECT_NE(none.find("'data-noise' (the task has none)"), std::string::npos) << none;
}

}  // namespace fist
