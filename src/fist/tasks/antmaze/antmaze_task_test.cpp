// The AntMaze task on the generic pipeline: a tiny end-to-end run, random starts, the reference
// controller from those starts, and a user's demo file in the wrong layout.
#include "fist/tasks/antmaze/antmaze_task.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "fist/common/error.h"
#include "fist/data/hdf5_io.h"
#include "fist/evaluation/rollout.h"
#include "fist/experiments/reproduction.h"
#include "fist/tasks/antmaze/ant_maze.h"
#include "fist/training/skill_trainer.h"
#include "fist/common/test_support.h"
#include "fist/experiments/eval_file_test_support.h"

namespace fist {
namespace {

AntMazeTaskConfig tiny_config() {
  AntMazeTaskConfig c = paper_antmaze_config();
  c.demos = 2;
  c.data_workers = 2;
  return c;
}

ReproductionOptions smoke_options(const Task& task, const std::string& variant, const std::string& dir_name) {
  ReproductionOptions o;
  o.variant = variant;
  o.budget = task.budget("smoke");
  o.work_dir = test_path(dir_name);
  o.progress = false;
  return o;
}

}  // namespace

// Every stage of the pipeline on the smoke budget: the files are written, the offline data never
// enters the walled-off region, the demos end at the region's target, and the summary is that of
// the episodes recorded: each one's length its steps when it succeeded and the cap when it did not.
TEST(AntMazeTask, RunsEveryStageEndToEnd) {
  const auto task = make_antmaze_task(tiny_config());
  ReproductionOptions o = smoke_options(*task, "right", "antmaze_smoke");
  o.methods = {"fist", "fist-no-pretrain"};
  const VariantResult r = reproduce_variant(*task, o);
  // FIST-no-pretrain trains AntMaze's own skill model (Z 32, beta 1e-3), as FIST's pretraining does.
  const auto model = model_config_of_stage(r.directory, "skills_demos_only");
  EXPECT_EQ(model.at("latent_dim"), 32);
  EXPECT_DOUBLE_EQ(model.at("beta").get<double>(), 1e-3);
  EXPECT_EQ(model.at("state_dim"), 29);
  for (const char* f : {"data.h5", "demos.h5", "result.json", "fist/seed0/eval.json", "fist/seed0/rollouts.png"})
    EXPECT_TRUE(std::filesystem::exists(r.directory + "/" + f)) << f;
  const MethodResult* fist = r.find("fist");
  ASSERT_NE(fist, nullptr);
  EXPECT_EQ(fist->per_seed.front().at(0).episodes, 4);  // 2 random starts x 2 runs
  const auto recorded = recorded_episodes(r.directory + "/fist/seed0/eval.json");
  ASSERT_EQ(recorded.size(), 4u);
  for (const auto& e : recorded) {
    const double success = e.metrics.at("success");
    EXPECT_TRUE(success == 0.0 || success == 1.0);
    EXPECT_TRUE(e.metrics.at("fell") == 0.0 || e.metrics.at("fell") == 1.0);
    EXPECT_EQ(e.metrics.at("length"), success == 1.0 ? e.steps : o.budget.max_steps);
    if (success == 0.0) EXPECT_EQ(e.steps, o.budget.max_steps);  // only success ends an episode early
  }
  expect_summary_of_episodes(fist->per_seed.front().at(0), task->metrics(), recorded, "success");

  const MazeLayout blocked = MazeLayout::builtin(maze_region("right").blocked_layout);
  const Dataset data = read_dataset(r.directory + "/data.h5");
  EXPECT_EQ(data.size(), 4 * 1001);
  for (int64_t t = 0; t < data.size(); ++t)
    ASSERT_TRUE(blocked.is_free(AntMazeGrid::cell_of(data.observations.at(t, 0), data.observations.at(t, 1)))) << t;
  const Dataset demos = read_dataset(r.directory + "/demos.h5");
  const auto episodes = split_episodes(demos);
  ASSERT_EQ(episodes.size(), 2u);
  const auto target = AntMazeGrid::centre(maze_region("right").target);
  for (const auto& e : episodes) {
    const double* last = demos.observations.row(e.end - 1);
    EXPECT_LE(std::hypot(last[0] - target[0], last[1] - target[1]), 0.5);
  }
  std::filesystem::remove_all(o.work_dir);
}

// AntMaze's own methods on the smoke budget: FIST (oracle), FIST with position targets, whose
// skills are pretrained and fine-tuned with an inverse model that reads only (x, y) of the target,
// and the egocentric ones from anywhere (offset targets, the ant's (x, y) hidden, a plan over (x, y)).
TEST(AntMazeTask, OracleAndPositionTargetMethodsRunEndToEnd) {
  const auto task = make_antmaze_task(tiny_config());
  ReproductionOptions o = smoke_options(*task, "left", "antmaze_task_methods");
  o.methods = {"fist-oracle", "fist-position", "fist-egocentric-anywhere"};
  const VariantResult r = reproduce_variant(*task, o);
  for (const char* m : {"fist-oracle", "fist-position", "fist-egocentric-anywhere"}) {
    const MethodResult* result = r.find(m);
    ASSERT_NE(result, nullptr) << m;
    EXPECT_EQ(result->per_seed.front().at(0).episodes, 4) << m;
    const double success = result->per_seed.front().at(0).metrics.at(1).mean;
    EXPECT_TRUE(success >= 0.0 && success <= 1.0) << m;
  }
  int position_models = 0, egocentric_models = 0;
  for (const auto& entry : std::filesystem::directory_iterator(r.directory)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("skills", 0) != 0 || !std::filesystem::exists(entry.path() / "model.pt")) continue;
    const auto model = load_skill_model((entry.path() / "model.pt").string());
    if (model->config().inverse_goal_dims == 2) {
      const bool egocentric = model->config().hidden_state_dims == 2;
      ++(egocentric ? egocentric_models : position_models);
      EXPECT_EQ(model->config().inverse_goal_relative, egocentric) << name;
      EXPECT_EQ(model->inverse->mlp->parameters().front().size(1), 29 + 2) << name;
    }
  }
  EXPECT_EQ(position_models, 2);  // pretrained and fine-tuned
  EXPECT_EQ(egocentric_models, 2);
  std::filesystem::remove_all(o.work_dir);
}

// Random starts lie in free cells outside the target's, differ between seeds, and the reference
// controller walks from them to the target.
TEST(AntMazeTask, ReferenceControllerReachesTheTargetFromRandomStarts) {
  const auto task = make_antmaze_task(tiny_config());
  const EvaluationScene scene = task->scene("left");
  const auto starts = scene.starts("random", Dataset(), 3, 5);
  ASSERT_EQ(starts.size(), 3u);
  EXPECT_NE(starts, scene.starts("random", Dataset(), 3, 6));
  const MazeLayout large = MazeLayout::builtin("large");
  for (const auto& s : starts) {
    ASSERT_EQ(s.size(), 29u);
    const MazeCell c = AntMazeGrid::cell_of(s[0], s[1]);
    EXPECT_TRUE(large.is_free(c));
    EXPECT_NE(c, maze_region("left").target);
  }
  RolloutConfig c;
  c.runs = 1;
  c.max_steps = 1000;
  c.env_threads = 2;
  auto controller = scene.reference(3);
  const Rollouts r = run_rollouts(scene.environment, scene.scorer, task->metrics(), *controller, starts, c);
  EXPECT_EQ(r.summary.metrics.at(1).mean, 1.0) << "success";
  EXPECT_EQ(r.summary.metrics.at(2).mean, 0.0) << "fell";
  EXPECT_LT(r.summary.metrics.at(0).mean, 1000.0);
}

TEST(AntMazeTask, DemoFilesInAnotherLayoutAreRefused) {
  const auto task = make_antmaze_task(tiny_config());
  Dataset d;
  d.observations = Array2D(3, 4);
  d.actions = Array2D(3, 2);
  d.rewards.assign(3, 0.0);
  d.terminals = {0, 0, 1};
  d.timeouts.assign(3, 0);
  try {
    task->check_demos(d, "point_demos.h5");
    ADD_FAILURE() << "PointMaze-shaped demos were accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("point_demos.h5"), std::string::npos) << m;
    EXPECT_NE(m.find("29 observation columns"), std::string::npos) << m;
  }
}

}  // namespace fist
