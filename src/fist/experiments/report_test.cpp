#include "fist/experiments/report.h"

#include <gtest/gtest.h>

#include "fist/common/error.h"
#include "fist/experiments/task.h"

#include "fist/tasks/pointmaze/pointmaze_task.h"

namespace fist {
namespace {

// A method whose every seed has `length` (+ k * jitter for seed k) and `success` under both protocols.
MethodResult method(const std::string& name, double length, double jitter, double success) {
  MethodResult m;
  m.method = name;
  for (int k = 0; k < 3; ++k) {
    m.seeds.push_back(static_cast<uint64_t>(k));
    EvaluationSummary s;
    s.episodes = 100;
    s.metrics = {{length + (k - 1) * jitter, 1.0}, {success, 0.0}};
    m.per_seed.push_back({s, s});
  }
  fill_across_seeds(m);
  return m;
}

VariantResult left_with(const std::vector<MethodResult>& methods) {
  VariantResult r;
  r.task = "pointmaze";
  r.variant = "left";
  r.protocols = {"random", "replay"};
  r.metrics = {"length", "success"};
  r.methods = methods;
  r.budget = "quick";
  return r;
}

std::string line_of(const std::string& md, const std::string& start) {
  const size_t b = md.find(start);
  if (b == std::string::npos) return "(no line starting '" + start + "')";
  return md.substr(b, md.find('\n', b) - b);
}

}  // namespace

// The paper has FIST ahead of BC+FT on Left (363.87 vs 1089.76 steps): the page says "as the paper
// found" only where our gap is beyond the spread across seeds.
TEST(Report, VerdictsOnThePapersOrderingRespectTheSpreadAcrossSeeds) {
  const auto task = make_pointmaze_task();
  const Budget budget = task->budget("quick");
  auto verdict = [&](const MethodResult& bc) {
    const std::string md = report_markdown(*task, {left_with({method("fist", 300, 10, 1.0), bc})}, budget, "r.png", "replay");
    return line_of(md, "- left: FIST length");
  };
  EXPECT_EQ(verdict(method("bc", 900, 10, 0.7)),
            "- left: FIST length 300.0 +- 8.2 vs bc 900.0 +- 8.2: FIST ahead beyond the spread across seeds, as "
            "the paper found");
  EXPECT_EQ(verdict(method("bc", 310, 60, 1.0)),
            "- left: FIST length 300.0 +- 8.2 vs bc 310.0 +- 49.0: FIST ahead, but within the spread across seeds: "
            "not shown");
  EXPECT_EQ(verdict(method("bc", 250, 10, 1.0)),
            "- left: FIST length 300.0 +- 8.2 vs bc 250.0 +- 8.2: FIST is not ahead, which disagrees with the paper");
}

// A baseline far better than the paper's is reported as weakening the paper's claim, not as a win.
TEST(Report, ABaselineStrongerThanThePapersWeakensTheClaim) {
  const auto task = make_pointmaze_task();
  const std::string md = report_markdown(*task, {left_with({method("fist", 300, 0, 1.0), method("bc", 320, 0, 1.0)})},
                                         task->budget("quick"), "r.png", "replay");
  EXPECT_EQ(line_of(md, "- left, bc: length"),
            "- left, bc: length 320.0 against the paper's 1089.76: better than the paper's (a stronger baseline "
            "weakens the paper's claim)");
  EXPECT_EQ(line_of(md, "- left, fist: length"), "(no line starting '- left, fist: length')");  // 300 vs 363.87: close
}

TEST(Report, UnknownProtocolIsNamed) {
  const auto task = make_pointmaze_task();
  try {
    report_markdown(*task, {left_with({method("fist", 300, 0, 1.0)})}, task->budget("quick"), "r.png", "corners");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown protocol 'corners' of PointMaze (expected one of: random, replay)"),
              std::string::npos)
        << e.what();
  }
}

// A budget's settings (what a result file records to tell budgets of one name apart) name the
// fine-tuning's rate schedule only when it is not constant, so that files written before the
// setting existed still match their budget; another schedule is another budget.
TEST(BudgetSettings, NameTheFineTuningScheduleOnlyWhenNotConstant) {
  Budget b;
  b.name = "paper";
  const std::string constant = budget_settings_json(b);
  EXPECT_EQ(constant.find("finetune_lr_schedule"), std::string::npos) << constant;
  b.finetune_lr_schedule = "cosine";
  const std::string cosine = budget_settings_json(b);
  EXPECT_NE(cosine.find("\"finetune_lr_schedule\":\"cosine\""), std::string::npos) << cosine;
  EXPECT_NE(cosine, constant);
}

// Data options given to `fist reproduce` are part of the budget's settings (so results of other
// data never merge), only when given, and read back from them for the results page.
TEST(BudgetSettings, RecordTheDataOptionsOnlyWhenGivenAndReadThemBack) {
  Budget b;
  b.name = "paper";
  b.data = "25 episodes per combination";
  const std::string none = budget_settings_json(b);
  EXPECT_EQ(none.find("data_options"), std::string::npos) << none;
  EXPECT_TRUE(data_options_of_settings(none).empty());
  EXPECT_TRUE(data_options_of_settings("").empty());  // a file older than the settings
  const Budget noisy = with_data_options(b, {{"data-start-noise", "0.25"}});
  EXPECT_EQ(noisy.data, "25 episodes per combination, --data-start-noise 0.25");
  const std::string settings = budget_settings_json(noisy);
  EXPECT_NE(settings, none);
  EXPECT_EQ(data_options_of_settings(settings), (std::map<std::string, std::string>{{"data-start-noise", "0.25"}}));
}

// The page `fist report` writes names the data options the results were made with, as the one
// `fist reproduce` writes does, and refuses to describe results of two data sets as one.
TEST(Report, NamesTheDataTheResultsWereMadeOnAndRefusesTwoDataSets) {
  const auto task = make_pointmaze_task();
  const Budget budget = task->budget("quick");
  VariantResult a = left_with({method("fist", 300, 0, 1.0)});
  a.directory = "runs/a/quick/left";
  a.budget_settings = budget_settings_json(with_data_options(budget, {{"data-noise", "0.1"}}));
  const auto options = common_data_options({a, a});
  EXPECT_EQ(options, (std::map<std::string, std::string>{{"data-noise", "0.1"}}));
  const std::string md = report_markdown(*task, {a}, with_data_options(budget, options), "r.png", "replay");
  EXPECT_NE(md.find(std::to_string(budget.transitions) + " offline transitions, --data-noise 0.1"), std::string::npos)
      << md;
  VariantResult b = a;
  b.directory = "runs/b/quick/left";
  b.budget_settings = budget_settings_json(budget);
  try {
    common_data_options({a, b});
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("runs/b/quick/left/result.json was made on other data (the default data) than "
                        "runs/a/quick/left/result.json (--data-noise 0.1)"),
              std::string::npos)
        << what;
  }
}

}  // namespace fist
