// Every method of the PointMaze comparison, trained at a tiny budget on a tiny maze (its own
// layout, region and target: nothing here is tuned to LARGE), against a policy that does nothing.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <set>
#include <string>

#include "fist/data/hdf5_io.h"
#include "fist/experiments/reproduction.h"
#include "fist/tasks/pointmaze/maze_data.h"
#include "fist/tasks/pointmaze/pointmaze_task.h"
#include "fist/common/test_support.h"

namespace fist {
namespace {

// Outputs zero actions: the point stays where it starts.
class StandStill final : public BatchPolicy {
 public:
  explicit StandStill(int64_t max_batch) : max_batch_(max_batch) {}
  int64_t max_batch() const override { return max_batch_; }
  int64_t observation_size() const override { return 4; }
  int64_t action_size() const override { return 2; }
  void reset(int64_t, uint64_t) override {}
  void act_batch(int64_t n, const double*, double* actions) override { std::fill(actions, actions + 2 * n, 0.0); }

 private:
  int64_t max_batch_;
};

// A 5 x 7 maze with two wall pillars; the target sits in the far corner from most starts.
PointMazeTaskConfig tiny_config() {
  PointMazeTaskConfig c;
  c.name = "tinymaze";
  c.maze = MazeLayout::parse("#######\\#OOOOO#\\#O#O#O#\\#OOOOO#\\#######", "tiny");
  c.regions = {{"corner", c.maze, {3, 5}}};  // the data covers the whole maze
  return c;
}

Budget tiny_budget() {
  Budget b;
  b.name = "tiny";
  b.transitions = 20000;
  b.skill_steps = 150;
  b.distance_steps = 100;
  b.distance_finetune_steps = 20;
  b.finetune_epochs = 10;
  b.eval_starts = 4;
  b.eval_runs = 2;
  b.max_steps = 400;
  return b;
}

}  // namespace

// Every registered method trains what it needs, acts, and gets closer to the goal than standing
// still: success above the zero policy's, or shorter episodes. The shared stages run once for all.
TEST(PointMazeMethods, EveryMethodBeatsStandingStillOnATinyMaze) {
  const auto task = make_pointmaze_task(tiny_config());
  ReproductionOptions o;
  o.variant = "corner";
  o.budget = tiny_budget();
  o.work_dir = test_path("tiny_methods");
  o.progress = false;
  o.methods = parse_method_list(task_method_list(*task), "all");
  const auto r = reproduce_variant(*task, o);
  ASSERT_EQ(r.methods.size(), task_method_list(*task).size());

  // The zero policy from the same random starts.
  const EvaluationScene scene = task->scene("corner");
  RolloutConfig rc;
  rc.runs = o.budget.eval_runs;
  rc.max_steps = o.budget.max_steps;
  StandStill still(16);
  const auto starts = scene.starts("random", Dataset(), o.budget.eval_starts, o.seed);
  const auto zero = run_rollouts(scene.environment, scene.scorer, task->metrics(), still, starts, rc).summary;
  ASSERT_EQ(zero.metrics[1].mean, 0.0);  // it never arrives
  ASSERT_EQ(zero.metrics[0].mean, 400.0);

  for (const auto& m : r.methods) {
    const EvaluationSummary& s = m.per_seed.front().at(0);
    std::printf("  %-18s length %6.1f  success %.2f\n", m.method.c_str(), s.metrics[0].mean, s.metrics[1].mean);
    EXPECT_EQ(s.episodes, 8) << m.method;
    EXPECT_GT(s.metrics[1].mean, zero.metrics[1].mean) << m.method << ": success " << s.metrics[1].mean;
    EXPECT_LT(s.metrics[0].mean, zero.metrics[0].mean) << m.method << ": length " << s.metrics[0].mean;
  }
  // FIST itself, the paper's method, reaches the goal from most starts.
  EXPECT_GE(r.find("fist")->per_seed.front().at(0).metrics[1].mean, 0.75);
  int pretraining_runs = 0;
  for (const auto& s : r.stages) pretraining_runs += s.stage == "skill pretraining";
  EXPECT_EQ(pretraining_runs, 1);  // shared by every method
  std::filesystem::remove_all(o.work_dir);
}

// The stages that train on the demos are keyed by them: a run with a demo file of the user's in a
// work directory that already holds a run on the generated demos trains its own stages (before,
// four such stages left the demos out of their key, so the trainer refused the second run), and
// both runs' results stand.
TEST(PointMazeMethods, EveryMethodThatTrainsOnTheDemosTrainsAnewOnAUsersDemoFile) {
  namespace fs = std::filesystem;
  const auto task = make_pointmaze_task(tiny_config());
  ReproductionOptions o;
  o.variant = "corner";
  o.budget = tiny_budget();
  o.budget.finetune_epochs = 2;
  o.budget.eval_starts = 1;
  o.budget.eval_runs = 1;
  o.work_dir = test_path("tiny_demo_files");
  o.progress = false;
  o.seeds = 1;
  o.methods = {"fist", "spirl-prior-ft", "fist-one-shot", "spirl-one-shot", "fist-no-pretrain", "fist-noisy-data",
               "bc", "goal-bc"};
  const auto generated = reproduce_variant(*task, o);

  MazeDemoConfig other;
  other.count = 3;
  other.seed = 7;
  const std::string demo_file = test_path("my_demos.h5");
  write_d4rl(demo_file, generate_maze_demos(tiny_config().maze, {3, 5}, other));
  o.demos_file = demo_file;
  const auto mine = reproduce_variant(*task, o);

  ASSERT_NE(mine.directory, generated.directory);
  for (const auto& name : o.methods) {
    ASSERT_NE(generated.find(name), nullptr) << name;
    ASSERT_NE(mine.find(name), nullptr) << name;
  }
  // Every stage that trains on the demos ran again (none came from the first run's cache; a stage
  // two methods share is trained by the first and read by the second), and each kind of stage now
  // has one directory per demo set.
  std::set<std::string> seen;
  for (const auto& s : mine.stages)
    if ((s.stage.find("fine-tuning") != std::string::npos || s.stage.find("demos alone") != std::string::npos ||
         s.stage.find("one demo") != std::string::npos) &&
        seen.insert(s.stage).second)
      EXPECT_FALSE(s.cached) << s.stage;
  EXPECT_GE(seen.size(), 8u);
  const std::string variant_dir = fs::path(generated.directory).string();
  for (const char* kind : {"skills_finetuned", "skills_one_shot", "distance_one_shot", "skills_noisy_finetuned",
                           "skills_demos_only", "distance_demos_only", "distance_finetuned"}) {
    int dirs = 0;
    for (const auto& entry : fs::directory_iterator(variant_dir))
      dirs += entry.path().filename().string().rfind(std::string(kind) + "-", 0) == 0;
    // skills_finetuned: FIST's and SPiRL-prior-FT's (settings differ), for each demo set.
    EXPECT_EQ(dirs, std::string(kind) == "skills_finetuned" ? 4 : 2) << kind;
  }
  // The first run's results are still where they were.
  EXPECT_TRUE(fs::exists(generated.directory + "/result.json"));
  EXPECT_TRUE(fs::exists(mine.directory + "/result.json"));
  fs::remove_all(o.work_dir);
}

}  // namespace fist
