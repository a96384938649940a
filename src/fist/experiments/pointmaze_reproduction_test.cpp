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
  for (const char* f : {"data.h5", "demos.h5", "result.json", "eval_fist.csv", "eval_fist.json", "rollouts.png"})
    EXPECT_TRUE(std::filesystem::exists(first.directory + "/" + f)) << f;
  EXPECT_EQ(first.fist.episodes, 4);
  EXPECT_EQ(first.oracle.success_rate, 1.0);
  const auto second = reproduce_pointmaze_region(o);
  for (const auto& s : second.stages)
    if (s.stage != "evaluation") EXPECT_TRUE(s.cached) << s.stage;
  EXPECT_EQ(second.fist.mean_length, first.fist.mean_length);  // evaluation is deterministic
  const std::string md = pointmaze_results_markdown({second}, o.budget);
  EXPECT_NE(md.find("| bottom |"), std::string::npos);
  EXPECT_NE(md.find("359.82"), std::string::npos);  // the paper's number beside ours
  EXPECT_THROW(pointmaze_budget("huge"), std::exception);
  std::filesystem::remove_all(o.work_dir);
}

}  // namespace fist
