#include "fist/experiments/pointmaze_reproduction.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace fist {

// The whole pipeline on the "smoke" budget: every stage runs, writes its outputs, and a rerun with
// the same settings finds every stage cached and reports the same evaluation.
TEST(PointMazeReproduction, RunsEveryStageAndCachesThemOnRerun) {
  PointMazeReproductionOptions o;
  o.region = "bottom";
  o.budget = pointmaze_budget("smoke");
  o.work_dir = testing::TempDir() + "/repro_smoke";
  o.progress = false;
  std::filesystem::remove_all(o.work_dir);
  const auto first = reproduce_pointmaze_region(o);
  ASSERT_EQ(first.stages.size(), 7u);
  for (const auto& s : first.stages) EXPECT_FALSE(s.cached) << s.stage;
  for (const char* f : {"data.h5", "demos.h5", "result.json", "fist/seed0/eval.csv", "fist/seed0/eval.json",
                        "fist/seed0/eval_demo_starts.json", "fist/seed0/rollouts.png", "eval_oracle.json"})
    EXPECT_TRUE(std::filesystem::exists(first.directory + "/" + f)) << f;
  EXPECT_EQ(first.fist.episodes, 4);
  EXPECT_EQ(first.oracle.success_rate, 1.0);
  const auto second = reproduce_pointmaze_region(o);
  for (const auto& s : second.stages)
    if (s.stage.rfind("evaluation", 0) != 0) EXPECT_TRUE(s.cached) << s.stage;
  EXPECT_EQ(second.fist.mean_length, first.fist.mean_length);  // evaluation is deterministic
  const std::string md = pointmaze_results_markdown({second}, o.budget);
  EXPECT_NE(md.find("| bottom |"), std::string::npos);
  EXPECT_NE(md.find("359.82"), std::string::npos);  // the paper's number beside ours
  EXPECT_THROW(pointmaze_budget("huge"), std::exception);
  std::filesystem::remove_all(o.work_dir);
}

// Every registered method trains what it needs and acts on the maze (smoke budget: the numbers mean
// nothing), the shared stages run once for all of them, and two seeds give two evaluations each.
TEST(PointMazeReproduction, EveryMethodTrainsAndActs) {
  PointMazeReproductionOptions o;
  o.region = "bottom";
  o.budget = pointmaze_budget("smoke");
  o.work_dir = testing::TempDir() + "/repro_methods";
  o.progress = false;
  o.methods = parse_method_list("all");
  o.seeds = 2;
  std::filesystem::remove_all(o.work_dir);
  const auto r = reproduce_pointmaze_region(o);
  ASSERT_EQ(r.methods.size(), pointmaze_methods().size());
  for (const auto& m : r.methods) {
    ASSERT_EQ(m.random_starts.size(), 2u) << m.method;
    for (const auto& s : m.random_starts) {
      EXPECT_EQ(s.episodes, 4) << m.method;
      EXPECT_GE(s.mean_length, 1.0) << m.method;
      EXPECT_LE(s.mean_length, 2000.0) << m.method;
    }
    EXPECT_TRUE(std::filesystem::exists(r.directory + "/" + m.method + "/seed1/eval.json")) << m.method;
  }
  int pretraining_runs = 0;
  for (const auto& s : r.stages) pretraining_runs += s.stage == "skill pretraining";
  EXPECT_EQ(pretraining_runs, 1);  // shared by every method and seed
  const std::string md = pointmaze_results_markdown({r}, o.budget);
  EXPECT_NE(md.find("| bottom | goal-bc | 2 |"), std::string::npos);
  EXPECT_NE(md.find("1127.47"), std::string::npos);  // the paper's BC+FT number beside ours
  std::filesystem::remove_all(o.work_dir);
}

TEST(PointMazeMethods, ListsParseAndUnknownNamesFail) {
  EXPECT_EQ(parse_method_list("all").size(), pointmaze_methods().size());
  EXPECT_EQ(parse_method_list("spirl,fist,spirl"), (std::vector<std::string>{"spirl", "fist"}));
  EXPECT_THROW(parse_method_list("fist,nope"), std::exception);
  EXPECT_THROW(parse_method_list("fist,,bc"), std::exception);
  PointMazeReproductionOptions o;
  o.methods = {"nope"};
  EXPECT_THROW(reproduce_pointmaze_region(o), std::exception);
}

}  // namespace fist
