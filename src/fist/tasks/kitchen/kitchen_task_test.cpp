// The Kitchen task on the generic pipeline: a tiny end-to-end run, the in-order reward of scripted
// episodes, the pretraining data without the excluded sub-task, and a user's demo file.
#include "fist/tasks/kitchen/kitchen_task.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "fist/common/error.h"
#include "fist/common/test_support.h"
#include "fist/experiments/eval_file_test_support.h"
#include "fist/data/hdf5_io.h"
#include "fist/evaluation/rollout.h"
#include "fist/experiments/reproduction.h"
#include "fist/tasks/kitchen/kitchen_data.h"
#include "fist/tasks/kitchen/kitchen_scorer.h"
#include "fist/tasks/kitchen/kitchen_test_support.h"

namespace fist {
namespace {

KitchenTaskConfig tiny_config() {
  KitchenTaskConfig c;
  c.model_folder = kitchen_folder();
  c.demos = 2;
  c.data_workers = 2;
  return c;
}

ReproductionOptions smoke_options(const Task& task, const std::string& dir_name) {
  ReproductionOptions o;
  o.variant = "task1";
  o.budget = task.budget("smoke");
  o.work_dir = test_path(dir_name);
  o.progress = false;
  return o;
}

// Holds the arm still: action 0 everywhere.
class StillPolicy final : public BatchPolicy {
 public:
  explicit StillPolicy(int64_t max_batch) : max_batch_(max_batch) {}
  int64_t max_batch() const override { return max_batch_; }
  int64_t observation_size() const override { return Kitchen::kObservationSize; }
  int64_t action_size() const override { return KitchenModel::kRobotDofs; }
  void reset(int64_t, uint64_t) override {}
  void act_batch(int64_t n, const double*, double* actions) override {
    std::fill(actions, actions + n * KitchenModel::kRobotDofs, 0.0);
  }

 private:
  int64_t max_batch_;
};

}  // namespace

// Each evaluation episode draws its own observation noise: the runs of the one start differ, and
// an episode is the same whether it ran alone, in a batch, or on several stepping threads.
// A task is named by its variant (task1), its number (1) or its sub-tasks, on every command.
TEST(KitchenTask, ATaskIsNamedByItsVariantNumberOrName) {
  const auto task = make_kitchen_task(tiny_config());
  const auto& paper = kitchen_paper_tasks();
  for (size_t t = 0; t < paper.size(); ++t) {
    const std::string variant = "task" + std::to_string(t + 1);
    EXPECT_EQ(task->variant_named(variant), variant);
    EXPECT_EQ(task->variant_named(std::to_string(t + 1)), variant);
    EXPECT_EQ(task->variant_named(paper[t].name), variant);
    EXPECT_EQ(&kitchen_paper_task(variant), &paper[t]);  // fist kitchen expert --task
  }
  expect_error([&] { task->variant_named("5"); }, {"'5'", "1 or task1"});
  EXPECT_THROW(task->variant_named("task0"), UsageError);
}

TEST(KitchenTask, EpisodesDrawTheirOwnNoiseWhateverTheBatchAndThreads) {
  KITCHEN_MODEL_OR_SKIP(model);
  const auto task = make_kitchen_task(tiny_config());
  const EvaluationScene scene = task->scene("task1");
  const auto starts = scene.starts("reset", Dataset(), 1, 0);
  ASSERT_EQ(starts.size(), 1u);
  RolloutConfig c;
  c.runs = 3;
  c.max_steps = 5;
  c.seed = 21;
  StillPolicy one(1), three(3);
  const auto metrics = task->metrics();
  const Rollouts alone = run_rollouts(scene.environment, scene.scorer, metrics, one, starts, c);
  c.env_threads = 2;
  const Rollouts batched = run_rollouts(scene.environment, scene.scorer, metrics, three, starts, c);
  ASSERT_EQ(alone.episodes.size(), 3u);
  EXPECT_NE(alone.episodes[0].observations, alone.episodes[1].observations);
  for (size_t k = 0; k < alone.episodes.size(); ++k)
    EXPECT_EQ(alone.episodes[k].observations, batched.episodes[k].observations) << k;
}

// The perturbed protocol moves only the arm's 7 joints, each by at most the noise, the same way
// for a seed and another way for another seed; the reset protocol is the reset alone.
TEST(KitchenTask, PerturbedStartsMoveOnlyTheArmWithinTheNoise) {
  KITCHEN_MODEL_OR_SKIP(model);
  const auto task = make_kitchen_task(tiny_config());
  const EvaluationScene scene = task->scene("task1", {{"start-noise", "0.2"}});
  const auto reset = scene.starts("reset", Dataset(), 5, 3);
  ASSERT_EQ(reset.size(), 1u);
  const auto starts = scene.starts("perturbed", Dataset(), 5, 3);
  ASSERT_EQ(starts.size(), 5u);
  double largest = 0;
  for (const auto& s : starts) {
    ASSERT_EQ(s.size(), reset.front().size());
    for (size_t i = 0; i < s.size(); ++i) {
      const double moved = std::abs(s[i] - reset.front()[i]);
      if (i < 7) {
        EXPECT_LE(moved, 0.2) << i;
        largest = std::max(largest, moved);
      } else {
        EXPECT_EQ(moved, 0.0) << i;
      }
    }
  }
  EXPECT_GT(largest, 0.1);
  EXPECT_NE(starts[0], starts[1]);
  EXPECT_EQ(scene.starts("perturbed", Dataset(), 5, 3), starts);
  EXPECT_NE(scene.starts("perturbed", Dataset(), 5, 4), starts);
  EXPECT_EQ(task->scene("task1", {{"start-noise", "0"}}).starts("perturbed", Dataset(), 2, 3).front(), reset.front());
  EXPECT_THROW(task->scene("task1", {{"start-noise", "-1"}}), Error);
  EXPECT_THROW(task->scene("task1", {{"start-noise", "0.1x"}}), Error);
  EXPECT_THROW(scene.starts("nowhere", Dataset(), 1, 0), Error);
}

// The data option --data-start-noise keys the offline data apart, except at 0, which is the
// reset's data; the demos' key never moves; a bad value names the flag.
TEST(KitchenTask, DataStartNoiseKeysTheOfflineDataApartButNotTheDemos) {
  KITCHEN_MODEL_OR_SKIP(model);  // the settings name the model's folder
  const auto task = make_kitchen_task(tiny_config());
  ASSERT_EQ(task->data_options().size(), 1u);
  EXPECT_EQ(task->data_options().front().name, "data-start-noise");
  Budget budget = task->budget("paper");
  const std::string reset = task->data_settings("task1", budget, 0);
  EXPECT_EQ(reset.find("start_noise"), std::string::npos);
  budget.data_options["data-start-noise"] = 0;
  EXPECT_EQ(task->data_settings("task1", budget, 0), reset);
  budget.data_options["data-start-noise"] = 0.25;
  const std::string moved = task->data_settings("task1", budget, 0);
  EXPECT_NE(moved, reset);
  EXPECT_NE(moved.find("\"start_noise\":0.25"), std::string::npos) << moved;
  EXPECT_EQ(task->demo_settings("task1", 0), make_kitchen_task(tiny_config())->demo_settings("task1", 0));
  const DataOption& option = task->data_options().front();
  expect_error([&] { parse_data_option(option, "-0.1", "--data-start-noise"); }, {"--data-start-noise", "-0.1", ">= 0"});
  expect_error([&] { parse_data_option(option, "0.1x", "--data-start-noise"); }, {"--data-start-noise", "0.1x"});
  expect_error([&] { check_data_options(*task, {{"start-noise", 0.1}}, "--experiment e.json"); },
               {"e.json", "start-noise", "data-start-noise"});
}

// Every stage of the pipeline on the smoke budget, from the expert's data to FIST's evaluation
// from D4RL's reset and from perturbed starts: the files are written, the pretraining data never
// completes the excluded sub-task (the top burner), and the sub-task count lies in 0..4. Goal-BC
// runs beside it: without the task's gradient clip its pretraining turned NaN within 5 steps on
// this data.
TEST(KitchenTask, RunsTaskOneEndToEnd) {
  KITCHEN_MODEL_OR_SKIP(model);
  const auto task = make_kitchen_task(tiny_config());
  ReproductionOptions o = smoke_options(*task, "kitchen_smoke");
  o.methods = {"fist", "goal-bc", "fist-no-pretrain"};
  const VariantResult r = reproduce_variant(*task, o);
  // FIST-no-pretrain trains the Kitchen's own skill model (E 128, 5 decoder blocks, beta 5e-4), as
  // FIST's pretraining does, not the mazes'.
  const auto no_pretrain = model_config_of_stage(r.directory, "skills_demos_only");
  EXPECT_EQ(no_pretrain.at("encoder_embed"), 128);
  EXPECT_EQ(no_pretrain.at("decoder_blocks"), 5);
  EXPECT_DOUBLE_EQ(no_pretrain.at("beta").get<double>(), 5e-4);
  EXPECT_EQ(no_pretrain.at("state_dim"), 60);
  EXPECT_EQ(no_pretrain.at("with_state_prior"), false);
  for (const char* f : {"data.h5", "demos.h5", "result.json", "fist/seed0/eval.json", "fist/seed0/rollouts.png"})
    EXPECT_TRUE(std::filesystem::exists(r.directory + "/" + f)) << f;
  for (const char* name : {"fist", "goal-bc", "fist-no-pretrain"}) {
    const MethodResult* method = r.find(name);
    ASSERT_NE(method, nullptr) << name;
    EXPECT_EQ(method->per_seed.front().at(0).episodes, 2) << name;  // one start (the reset), 2 runs
    EXPECT_EQ(method->per_seed.front().at(1).starts, 2) << name;    // perturbed: 2 starts, once each
    EXPECT_EQ(method->per_seed.front().at(1).episodes, 2) << name;
    // Each episode counts whole sub-tasks, at most the task's 4, and ends early only when all are
    // done; the summary is the mean of the recorded episodes.
    for (const char* suffix : {"", "_perturbed"}) {
      const auto episodes =
          recorded_episodes(r.directory + "/" + name + "/seed0/eval" + std::string(suffix) + ".json");
      ASSERT_EQ(episodes.size(), 2u) << name << suffix;
      for (const auto& e : episodes) {
        const double done = e.metrics.at("subtasks");
        EXPECT_TRUE(done == std::floor(done) && done >= 0 && done <= 4) << name << suffix << ": " << done;
        if (e.steps < o.budget.max_steps) EXPECT_EQ(done, 4.0) << name << suffix;
      }
      expect_summary_of_episodes(method->per_seed.front().at(suffix[0] ? 1 : 0), task->metrics(), episodes);
    }
  }

  const Dataset data = read_dataset(r.directory + "/data.h5");
  const auto summaries = summarize_kitchen_episodes(data, "data.h5");
  ASSERT_FALSE(summaries.empty());
  for (const auto& s : summaries)
    for (KitchenSubtask done : s.completed) EXPECT_NE(done, KitchenSubtask::TopBurner) << "episode at row " << s.begin;
  const Dataset demos = read_dataset(r.directory + "/demos.h5");
  EXPECT_EQ(split_episodes(demos).size(), 2u);
  std::filesystem::remove_all(o.work_dir);
}

// The episode scorer's reward of a scripted episode is the number of sub-tasks it completed in
// the task's order, here all four of paper task 1.
TEST(KitchenTask, ScorerCountsTheSubtasksAScriptedEpisodeCompletesInOrder) {
  KITCHEN_MODEL_OR_SKIP(model);
  KitchenEpisodeConfig e;
  e.model = model;
  const KitchenTask order = kitchen_paper_task("1").order;
  const Dataset episodes = generate_kitchen_episodes(order, 2, 11, e);
  const auto summaries = summarize_kitchen_episodes(episodes, "expert");
  ASSERT_EQ(summaries.size(), 2u);
  Kitchen env(model);
  for (const auto& s : summaries) {
    KitchenScorer scorer(order);
    scorer.begin(env, episodes.observations.row(s.begin));
    for (int64_t t = 1; t < s.length; ++t) scorer.after_step(env, episodes.observations.row(s.begin + t), static_cast<int>(t));
    double metric = -1;
    scorer.finish(static_cast<int>(s.length), 280, &metric);
    size_t in_order = 0;
    while (in_order < s.completed.size() && in_order < order.size() && s.completed[in_order] == order[in_order]) ++in_order;
    EXPECT_EQ(metric, static_cast<double>(in_order));
    EXPECT_EQ(metric, 4.0);
  }
}

// A user's demo file replaces the generated demos (its results go apart, under demos-<hash>); a
// file that is not in the kitchen's layout fails, naming the file.
TEST(KitchenTask, UserDemoFileReplacesTheGeneratedDemos) {
  KITCHEN_MODEL_OR_SKIP(model);
  const auto task = make_kitchen_task(tiny_config());
  ReproductionOptions o = smoke_options(*task, "kitchen_user_demos");
  std::filesystem::create_directories(o.work_dir);
  KitchenEpisodeConfig e;
  e.model = model;
  const Dataset mine = generate_kitchen_episodes(kitchen_paper_task("1").order, 1, 99, e);
  o.demos_file = o.work_dir + "/my_demos.h5";
  write_d4rl(o.demos_file, mine);
  const VariantResult r = reproduce_variant(*task, o);
  EXPECT_NE(r.directory.find("/demos-"), std::string::npos) << r.directory;
  EXPECT_TRUE(read_dataset(r.directory + "/demos.h5") == read_dataset(o.demos_file));

  Dataset wrong = mine;
  wrong.actions = Array2D(wrong.size(), 4);
  o.demos_file = o.work_dir + "/wrong.h5";
  write_d4rl(o.demos_file, wrong);
  try {
    reproduce_variant(*task, o);
    ADD_FAILURE() << "a demo file with 4 action columns was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("wrong.h5"), std::string::npos) << error.what();
  }
  std::filesystem::remove_all(o.work_dir);
}

}  // namespace fist
