// The PointMaze task on the generic pipeline: stages, caching, results, methods and the report.
#include "fist/tasks/pointmaze/pointmaze_task.h"

#include <gtest/gtest.h>

#include "fist/common/error.h"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/experiments/report.h"
#include "fist/experiments/reproduction.h"
#include "fist/common/test_support.h"
#include "fist/experiments/eval_file_test_support.h"

namespace fist {
namespace {

const Task& paper_task() {
  static const auto task = make_pointmaze_task();
  return *task;
}

// The smoke budget on one region in a fresh temporary work directory, without progress lines.
ReproductionOptions smoke_options(const Task& task, const std::string& variant, const std::string& dir_name) {
  ReproductionOptions o;
  o.variant = variant;
  o.budget = task.budget("smoke");
  o.work_dir = test_path(dir_name);
  o.progress = false;
  return o;
}

double metric(const VariantResult& r, const std::string& method, const std::string& protocol, const std::string& name) {
  const MethodResult* m = r.find(method);
  EXPECT_NE(m, nullptr) << method;
  if (!m) return -1;
  const size_t p = std::find(r.protocols.begin(), r.protocols.end(), protocol) - r.protocols.begin();
  const size_t q = std::find(r.metrics.begin(), r.metrics.end(), name) - r.metrics.begin();
  return m->per_seed.front().at(p).metrics.at(q).mean;
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

// The whole pipeline on the "smoke" budget: every stage runs, writes its outputs, and a rerun with
// the same settings finds every stage cached and reports the same evaluation, in the same work
// directory or a moved one.
TEST(PointMazeTask, RunsEveryStageAndCachesThemOnRerun) {
  const ReproductionOptions o = smoke_options(paper_task(), "bottom", "repro_smoke");
  const auto first = reproduce_variant(paper_task(), o);
  ASSERT_EQ(first.stages.size(), 7u);
  for (const auto& s : first.stages) EXPECT_FALSE(s.cached) << s.stage;
  for (const char* f : {"data.h5", "demos.h5", "result.json", "fist/seed0/eval.csv", "fist/seed0/eval.json",
                        "fist/seed0/eval_replay.json", "fist/seed0/rollouts.png", "fist/seed0/rollouts_replay.png",
                        "fist/seed0/starts.csv", "reference/seed0/eval.json", "reference/seed0/eval_replay.json",
                        "per_start.csv", "per_start_replay.csv"})
    EXPECT_TRUE(std::filesystem::exists(first.directory + "/" + f)) << f;
  EXPECT_EQ(first.methods.front().per_seed.front().at(0).episodes, 4);  // 2 random starts x 2 runs
  EXPECT_EQ(first.reference_name, "waypoint oracle");
  EXPECT_EQ(first.reference.at(0).metrics.at(1).mean, 1.0);  // the oracle always arrives
  const auto second = reproduce_variant(paper_task(), o);
  for (const auto& s : second.stages)
    if (s.stage.rfind("evaluation", 0) != 0) EXPECT_TRUE(s.cached) << s.stage;
  EXPECT_EQ(metric(second, "fist", "random", "length"), metric(first, "fist", "random", "length"));  // deterministic
  EXPECT_EQ(metric(second, "fist", "replay", "length"), metric(first, "fist", "replay", "length"));
  const std::string md = results_markdown(paper_task(), {second}, o.budget);
  EXPECT_NE(md.find("| bottom | random starts | fist |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 359.82 +- 3.62 |"), std::string::npos) << md;  // the paper's FIST length beside ours
  // A moved work directory keeps its cache, fine-tuning stages (keyed by their start model) included.
  ReproductionOptions moved = o;
  moved.work_dir = o.work_dir + "_moved";
  std::filesystem::remove_all(moved.work_dir);
  std::filesystem::rename(o.work_dir, moved.work_dir);
  const auto third = reproduce_variant(paper_task(), moved);
  for (const auto& s : third.stages)
    if (s.stage.rfind("evaluation", 0) != 0) EXPECT_TRUE(s.cached) << s.stage;
  EXPECT_EQ(metric(third, "fist", "random", "length"), metric(first, "fist", "random", "length"));
  std::filesystem::remove_all(moved.work_dir);
}

// Random starts are drawn anew for every evaluation seed (every method of a seed meets the same
// ones), are never the demos' first states, and the per-start table lists each of them.
TEST(PointMazeTask, RandomStartsDifferBetweenSeedsAndFromTheDemos) {
  ReproductionOptions o = smoke_options(paper_task(), "left", "repro_starts");
  o.methods = {"fist", "spirl"};
  o.seeds = 2;
  o.budget.eval_starts = 6;
  const auto r = reproduce_variant(paper_task(), o);
  auto starts_of = [&](const std::string& method, int seed, const std::string& suffix) {
    const auto j = nlohmann::json::parse(
        read_text_file(r.directory + "/" + method + "/seed" + std::to_string(seed) + "/eval" + suffix + ".json"));
    return j.at("start_states").get<std::vector<std::vector<double>>>();
  };
  const auto seed0 = starts_of("fist", 0, ""), seed1 = starts_of("fist", 1, "");
  ASSERT_EQ(seed0.size(), 6u);
  ASSERT_EQ(seed1.size(), 6u);
  EXPECT_NE(seed0, seed1);
  for (const auto& s : seed0) EXPECT_EQ(std::count(seed1.begin(), seed1.end(), s), 0);
  EXPECT_EQ(starts_of("spirl", 1, ""), seed1);  // the same starts for every method of a seed
  const auto demo_starts = starts_of("fist", 0, "_replay");
  EXPECT_EQ(starts_of("fist", 1, "_replay"), demo_starts);  // replay: the demos' own first states
  for (const auto& seed : {seed0, seed1})
    for (const auto& s : seed) EXPECT_EQ(std::count(demo_starts.begin(), demo_starts.end(), s), 0);
  // The per-start table: a header and one row per seed and start, with the reference and both methods.
  const std::string table = read_text_file(r.directory + "/per_start.csv");
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 13);
  EXPECT_NE(table.find("reference:success,fist:length,fist:success,spirl:length"), std::string::npos) << table;
  const EvaluationSummary& s = r.find("fist")->per_seed.at(1).at(0);
  EXPECT_EQ(s.starts, 6);
  expect_summary_of_episodes(s, paper_task().metrics(), recorded_episodes(r.directory + "/fist/seed1/eval.json"),
                             "success");
  std::filesystem::remove_all(o.work_dir);
}

// The data stage's key holds every generator setting and the generator's version, so a change to
// any of them makes new data instead of reusing a stale file.
TEST(PointMazeTask, DataKeyHoldsEveryGeneratorSetting) {
  const MazeLayout blocked = MazeLayout::builtin("left-blocked");
  const MazeDataConfig base;
  const std::string key = maze_data_settings(blocked, base);
  EXPECT_EQ(nlohmann::json::parse(key).at("version").get<int>(), kMazeDataGeneratorVersion);
  std::vector<MazeDataConfig> changed(7, base);
  changed[0].transitions += 1;
  changed[1].seed += 1;
  changed[2].action_noise = 1.5;
  changed[3].max_episode_steps = 400;
  changed[4].controller.p_gain = 9.0;
  changed[5].controller.d_gain = -2.0;
  changed[6].controller.waypoint_noise = 0.0;
  for (size_t k = 0; k < changed.size(); ++k) EXPECT_NE(maze_data_settings(blocked, changed[k]), key) << k;
  EXPECT_NE(maze_data_settings(MazeLayout::builtin("right-blocked"), base), key);
  // The demo key holds the count and the region's target.
  EXPECT_NE(paper_task().demo_settings("left", 0), paper_task().demo_settings("right", 0));
  EXPECT_NE(nlohmann::json::parse(paper_task().demo_settings("left", 0)).value("count", 0), 0);
}

// A method builds its policy without training what it does not use: BC+FT alone trains no skill model.
TEST(PointMazeTask, BaselineAloneTrainsNoSkillModel) {
  ReproductionOptions o = smoke_options(paper_task(), "left", "repro_bc_alone");
  o.methods = {"bc"};
  const auto r = reproduce_variant(paper_task(), o);
  for (const auto& s : r.stages) {
    EXPECT_EQ(s.stage.find("skill"), std::string::npos) << s.stage;
    EXPECT_EQ(s.stage.find("distance"), std::string::npos) << s.stage;
  }
  std::filesystem::remove_all(o.work_dir);
}

// FIST's and SPiRL's one-demo runs fine-tune the same skills on the same first demo: the second
// method finds that stage cached, and neither fine-tunes the skills on all ten demos.
TEST(PointMazeTask, OneShotMethodsShareTheirFineTuningOnTheFirstDemo) {
  ReproductionOptions o = smoke_options(paper_task(), "left", "repro_one_shot");
  o.methods = {"fist-one-shot", "spirl-one-shot"};
  const auto r = reproduce_variant(paper_task(), o);
  std::vector<bool> one_demo_cached;
  for (const auto& s : r.stages) {
    if (s.stage == "skill fine-tuning on one demo") one_demo_cached.push_back(s.cached);
    EXPECT_NE(s.stage, "skill fine-tuning") << "the ten demos' fine-tuning ran";
  }
  EXPECT_EQ(one_demo_cached, (std::vector<bool>{false, true}));
  ASSERT_NE(r.find("spirl-one-shot"), nullptr);
  EXPECT_EQ(r.find("spirl-one-shot")->per_seed.front().at(0).episodes, 4);
  std::filesystem::remove_all(o.work_dir);
}

// The baselines' models are keyed on the data they train on: new data trains them anew instead of
// failing on the earlier data's run in the same folder, and the earlier data's results are set
// aside, not merged with the new ones.
TEST(PointMazeTask, OtherDataTrainsBaselinesAnewAndSetsEarlierResultsAside) {
  ReproductionOptions o = smoke_options(paper_task(), "left", "repro_bc_other_data");
  const std::vector<std::string> order = {"bc", "goal-bc"};
  o.methods = order;
  const auto first = reproduce_variant(paper_task(), o);
  o.budget.transitions += 500;
  o.methods = {"goal-bc"};
  const auto other = reproduce_variant(paper_task(), o);
  int pretrained = 0;
  for (const auto& s : other.stages)
    if (s.stage == "goal_bc pretraining") {
      EXPECT_FALSE(s.cached);
      ++pretrained;
    }
  EXPECT_EQ(pretrained, 1);
  ASSERT_EQ(other.methods.size(), 1u);
  EXPECT_EQ(other.methods[0].method, "goal-bc");
  EXPECT_EQ(read_result(paper_task(), order, first.directory + "/result.replaced.json").methods.size(), 2u);
  EXPECT_NE(read_result(paper_task(), order, first.directory + "/result.json").inputs, "");
  std::filesystem::remove_all(o.work_dir);
}

// Adding a method to a finished comparison runs only that method and keeps the others' results;
// fine-tuning only the priors writes its results apart from the paper setting's.
TEST(PointMazeTask, LaterRunsAddMethodsAndFinetuneModesKeepApart) {
  ReproductionOptions o = smoke_options(paper_task(), "left", "repro_merge");
  const std::vector<std::string> order = [] {
    std::vector<std::string> names;
    for (const auto& m : task_method_list(paper_task())) names.push_back(m.name);
    return names;
  }();
  o.methods = {"fist"};
  const auto first = reproduce_variant(paper_task(), o);
  o.methods = {"spirl"};
  const auto second = reproduce_variant(paper_task(), o);
  ASSERT_EQ(second.methods.size(), 2u);
  EXPECT_EQ(second.methods[0].method, "fist");  // registry order, kept from the first run
  EXPECT_EQ(metric(second, "fist", "random", "length"), metric(first, "fist", "random", "length"));
  EXPECT_EQ(second.methods[1].method, "spirl");
  EXPECT_EQ(read_result(paper_task(), order, second.directory + "/result.json").methods.size(), 2u);

  o.finetune = "inverse";
  o.methods = {"fist"};
  const auto inverse = reproduce_variant(paper_task(), o);
  EXPECT_EQ(inverse.directory, first.directory + "/finetune-inverse");
  ASSERT_EQ(inverse.methods.size(), 1u);
  EXPECT_TRUE(std::filesystem::exists(inverse.directory + "/fist/seed0/eval.json"));
  for (const auto& s : inverse.stages)  // the data and the pretrained models are shared
    if (s.stage == "skill pretraining" || s.stage == "offline data") EXPECT_TRUE(s.cached) << s.stage;
  EXPECT_EQ(read_result(paper_task(), order, first.directory + "/result.json").methods.size(), 2u);

  o.finetune = "all";
  o.finetune_epochs = static_cast<int>(o.budget.finetune_epochs) + 2;  // other epochs: their own results
  const auto longer = reproduce_variant(paper_task(), o);
  EXPECT_EQ(longer.directory, first.directory + "/finetune-epochs-" + std::to_string(o.finetune_epochs));
  Budget tuned = o.budget;
  tuned.finetune_epochs = o.finetune_epochs;
  EXPECT_EQ(longer.budget_settings, budget_settings_json(tuned));
  EXPECT_EQ(read_results(paper_task(), o.work_dir, {"left"}, "all", o.finetune_epochs).at(0).budget_settings,
            longer.budget_settings);
  EXPECT_EQ(read_result(paper_task(), order, first.directory + "/result.json").methods.size(), 2u);
  o.finetune_epochs = 0;

  o.seed = 1;  // other data: the earlier methods' results no longer hold
  const auto reseeded = reproduce_variant(paper_task(), o);
  EXPECT_EQ(reseeded.methods.size(), 1u);
  EXPECT_EQ(read_result(paper_task(), order, first.directory + "/result.replaced.json").methods.size(), 2u);

  o.budget.finetune_epochs += 1;  // the same budget name with other numbers (a later build's)
  o.methods = {"spirl"};
  const auto retuned = reproduce_variant(paper_task(), o);
  ASSERT_EQ(retuned.methods.size(), 1u);
  EXPECT_EQ(retuned.methods[0].method, "spirl");
  const auto aside = read_result(paper_task(), order, first.directory + "/result.replaced.json");
  ASSERT_EQ(aside.methods.size(), 1u);
  EXPECT_EQ(aside.methods[0].method, "fist");
  EXPECT_EQ(read_result(paper_task(), order, first.directory + "/result.json").budget_settings,
            budget_settings_json(o.budget));
  const std::string missing = o.work_dir + "/nowhere/result.json";
  EXPECT_NE(error_of([&] { read_result(paper_task(), order, missing); }).find(missing), std::string::npos);
  std::filesystem::remove_all(o.work_dir);
}

TEST(PointMazeTask, MethodListsParseAndUnknownNamesFail) {
  const auto methods = task_method_list(paper_task());
  EXPECT_EQ(parse_method_list(methods, "all").size(), methods.size());
  EXPECT_EQ(parse_method_list(methods, "spirl,fist,spirl"), (std::vector<std::string>{"spirl", "fist"}));
  const std::string unknown = error_of([&] { parse_method_list(methods, "fist,nope"); });
  EXPECT_NE(unknown.find("unknown method 'nope'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("fist-oracle"), std::string::npos) << unknown;  // lists the task's own methods too
  EXPECT_NE(error_of([&] { parse_method_list(methods, "fist,,bc"); }).find("empty name in 'fist,,bc'"),
            std::string::npos);
  ReproductionOptions o;
  o.variant = "left";
  o.methods = {"nope"};
  EXPECT_NE(error_of([&] { reproduce_variant(paper_task(), o); }).find("unknown method 'nope'"), std::string::npos);
  o.methods = {"fist"};
  o.variant = "top";
  EXPECT_NE(error_of([&] { reproduce_variant(paper_task(), o); }).find("unknown PointMaze region 'top'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { paper_task().budget("huge"); }).find("unknown budget 'huge'"), std::string::npos);
}

// The results page is built from the result.json files alone, and its main table names the method
// it shows (here SPiRL, run first).
TEST(PointMazeTask, ReportComesFromTheResultFilesAndNamesTheMethodShown) {
  ReproductionOptions o = smoke_options(paper_task(), "left", "repro_report");
  o.methods = {"spirl", "bc"};
  EXPECT_NE(error_of([&] { read_results(paper_task(), o.work_dir); }).find("no <region>/result.json found"),
            std::string::npos);
  const auto run = reproduce_variant(paper_task(), o);
  const auto read = read_results(paper_task(), o.work_dir);
  ASSERT_EQ(read.size(), 1u);
  ASSERT_EQ(read[0].methods.size(), 2u);
  EXPECT_EQ(read[0].methods[0].method, "spirl");
  EXPECT_EQ(metric(read[0], "bc", "replay", "length"), metric(run, "bc", "replay", "length"));
  const std::string md = report_markdown(paper_task(), read, o.budget, "results.png", "replay");
  EXPECT_NE(md.find("| left | random starts | spirl |"), std::string::npos) << md;
  EXPECT_EQ(md.find("| left | random starts | fist |"), std::string::npos) << md;
  EXPECT_NE(md.find("| left | bc | the paper's | 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 1089.76 | 0.74 |"), std::string::npos) << md;  // the paper's BC+FT beside ours
  const std::string png = o.work_dir + "/results.png";
  render_report_png(paper_task(), read, "replay", png);
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
  std::filesystem::remove_all(o.work_dir);
}

}  // namespace fist
