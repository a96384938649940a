#include "fist/experiments/pointmaze_reproduction.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace fist {

namespace {

// The smoke budget on one region in a fresh temporary work directory, without progress lines.
PointMazeReproductionOptions smoke_options(const std::string& region, const std::string& dir_name) {
  PointMazeReproductionOptions o;
  o.region = region;
  o.budget = pointmaze_budget("smoke");
  o.work_dir = testing::TempDir() + "/" + dir_name;
  o.progress = false;
  std::filesystem::remove_all(o.work_dir);
  return o;
}

}  // namespace

// The whole pipeline on the "smoke" budget: every stage runs, writes its outputs, and a rerun with
// the same settings finds every stage cached and reports the same evaluation.
TEST(PointMazeReproduction, RunsEveryStageAndCachesThemOnRerun) {
  PointMazeReproductionOptions o = smoke_options("bottom", "repro_smoke");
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
  PointMazeReproductionOptions o = smoke_options("bottom", "repro_methods");
  o.methods = parse_method_list("all");
  o.seeds = 2;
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

// Adding a method to a finished comparison runs only that method and keeps the others' results;
// fine-tuning only the priors writes its results apart from the paper setting's.
TEST(PointMazeReproduction, LaterRunsAddMethodsAndFinetuneModesKeepApart) {
  PointMazeReproductionOptions o = smoke_options("left", "repro_merge");
  o.methods = {"fist"};
  const auto first = reproduce_pointmaze_region(o);
  o.methods = {"spirl"};
  const auto second = reproduce_pointmaze_region(o);
  ASSERT_EQ(second.methods.size(), 2u);
  EXPECT_EQ(second.methods[0].method, "fist");  // registry order, kept from the first run
  EXPECT_EQ(second.methods[0].length_random.mean, first.methods[0].length_random.mean);
  EXPECT_EQ(second.methods[1].method, "spirl");
  EXPECT_EQ(read_pointmaze_result(second.directory + "/result.json").methods.size(), 2u);

  o.finetune = "inverse";
  o.methods = {"fist"};
  const auto inverse = reproduce_pointmaze_region(o);
  EXPECT_EQ(inverse.directory, first.directory + "/finetune-inverse");
  ASSERT_EQ(inverse.methods.size(), 1u);
  EXPECT_TRUE(std::filesystem::exists(inverse.directory + "/fist/seed0/eval.json"));
  for (const auto& s : inverse.stages)  // the data and the pretrained models are shared
    if (s.stage == "skill pretraining" || s.stage == "offline data") EXPECT_TRUE(s.cached) << s.stage;
  EXPECT_EQ(read_pointmaze_result(first.directory + "/result.json").methods.size(), 2u);

  o.finetune = "all";
  o.seed = 1;  // other data: the earlier methods' results no longer hold
  const auto reseeded = reproduce_pointmaze_region(o);
  EXPECT_EQ(reseeded.methods.size(), 1u);
  EXPECT_EQ(read_pointmaze_result(first.directory + "/result.replaced.json").methods.size(), 2u);  // set aside
  EXPECT_THROW(read_pointmaze_result(o.work_dir + "/nowhere/result.json"), std::exception);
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

#include "fist/experiments/pointmaze_report.h"

namespace fist {

// The results page is built from the result.json files alone: a smoke run, then the report.
TEST(PointMazeReport, PageAndChartComeFromTheResultFiles) {
  PointMazeReproductionOptions o = smoke_options("left", "repro_report");
  o.methods = {"fist", "spirl", "bc"};
  EXPECT_THROW(read_pointmaze_results(o.work_dir), std::exception);  // nothing there yet
  const auto run = reproduce_pointmaze_region(o);
  const auto read = read_pointmaze_results(o.work_dir);
  ASSERT_EQ(read.size(), 1u);
  ASSERT_EQ(read[0].methods.size(), 3u);
  EXPECT_EQ(read[0].methods[1].method, "spirl");
  EXPECT_EQ(read[0].methods[2].length_demo.mean, run.methods[2].length_demo.mean);
  const std::string md = pointmaze_report_markdown(read, o.budget, "results.png");
  EXPECT_NE(md.find("| left | bc | 1 |"), std::string::npos);
  EXPECT_NE(md.find("FIST"), std::string::npos);
  EXPECT_NE(md.find("ahead of bc"), std::string::npos);  // the paper's claim is checked either way
  const std::string png = o.work_dir + "/results.png";
  render_pointmaze_report_png(read, true, png);
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
  std::filesystem::remove_all(o.work_dir);
}

}  // namespace fist
