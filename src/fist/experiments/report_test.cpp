#include "fist/experiments/report.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
  const Budget noisy = with_data_options(b, {{"data-start-noise", 0.25}});
  EXPECT_EQ(noisy.data, "25 episodes per combination, --data-start-noise 0.25");
  const std::string settings = budget_settings_json(noisy);
  EXPECT_NE(settings, none);
  EXPECT_EQ(data_options_of_settings(settings), (std::map<std::string, double>{{"data-start-noise", 0.25}}));
  // Files before the options were typed held the value's text.
  EXPECT_EQ(data_options_of_settings(R"({"data_options": {"data-start-noise": "0.25"}})"),
            (std::map<std::string, double>{{"data-start-noise", 0.25}}));
}

// The page `fist report` writes names the data options the results were made with, as the one
// `fist reproduce` writes does, and refuses to describe results of two data sets as one.
TEST(Report, NamesTheDataTheResultsWereMadeOnAndRefusesTwoDataSets) {
  const auto task = make_pointmaze_task();
  const Budget budget = task->budget("quick");
  VariantResult a = left_with({method("fist", 300, 0, 1.0)});
  a.directory = "runs/a/quick/left";
  a.budget_settings = budget_settings_json(with_data_options(budget, {{"data-noise", 0.1}}));
  const auto options = common_data_options({a, a});
  EXPECT_EQ(options, (std::map<std::string, double>{{"data-noise", 0.1}}));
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

// One page, one code: results of two code versions are refused, naming both and a method of each,
// unless allowed; the page then says which version made which method.
TEST(Report, RefusesResultsOfTwoCodeVersionsUnlessToldAndThenNamesThem) {
  const auto task = make_pointmaze_task();
  const Budget budget = task->budget("quick");
  MethodResult fist = method("fist", 300, 10, 1.0), bc = method("bc", 900, 10, 0.7);
  fist.code_version = "0.1.0+aaaa";
  bc.code_version = "0.1.0+bbbb";
  VariantResult mixed = left_with({fist, bc});
  try {
    check_code_versions({mixed}, false, "runs/quick");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the result.json files under runs/quick come from 2 code versions: "
                                         "'0.1.0+aaaa' (left: fist); '0.1.0+bbbb' (left: bc)"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("--mixed-versions"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(check_code_versions({mixed}, true, "runs/quick"));
  const std::string md = report_markdown(*task, {mixed}, budget, "r.png", "replay");
  EXPECT_EQ(line_of(md, "Code: "),
            "Code: mixed versions (`fist report --mixed-versions`): `0.1.0+aaaa` made left: fist; `0.1.0+bbbb` made "
            "left: bc.");

  bc.code_version = fist.code_version;
  VariantResult one = left_with({fist, bc});
  one.code = R"({"version": "0.1.0+aaaa", "build_type": "Release", "blas": "libblas.so.3"})";
  EXPECT_NO_THROW(check_code_versions({one}, false, "runs/quick"));
  EXPECT_EQ(line_of(report_markdown(*task, {one}, budget, "r.png", "replay"), "Code: "),
            "Code: fist `0.1.0+aaaa` (Release build, BLAS libblas.so.3).");
  // With the CPU it ran on, where the file records it.
  one.code = R"({"version": "0.1.0+aaaa", "build_type": "Release", "blas": "libblas.so.3", "cpu": "AMD EPYC 7B13"})";
  EXPECT_EQ(line_of(report_markdown(*task, {one}, budget, "r.png", "replay"), "Code: "),
            "Code: fist `0.1.0+aaaa` (Release build, BLAS libblas.so.3, CPU AMD EPYC 7B13).");
  // Files older than the record hold one version, unrecorded, and still make a page.
  EXPECT_NO_THROW(check_code_versions({left_with({method("fist", 300, 10, 1.0)})}, false, "runs/quick"));
}

// result.json keeps what made each method's numbers (the code's version, the method's origin) and
// what made the file; a file older than the origin record gets the origin this build gives the name.
TEST(ResultFile, RoundTripsTheCodeVersionsAndOrigins) {
  const auto task = make_pointmaze_task();
  MethodResult fist = method("fist", 300, 10, 1.0), anywhere = method("fist-anywhere", 280, 10, 1.0);
  fist.code_version = "0.1.0+aaaa";
  fist.origin = "paper";
  anywhere.code_version = "0.1.0+bbbb";
  VariantResult r = left_with({fist, anywhere});  // fist-anywhere as an older file left it: no origin
  r.code = R"({"blas":"libblas.so.3","build_type":"Release","version":"0.1.0+bbbb"})";
  const VariantResult back = read_result(*task, {}, nlohmann::json::parse(result_json(r)), "runs/left/result.json");
  ASSERT_EQ(back.methods.size(), 2u);
  EXPECT_EQ(back.methods[0].code_version, "0.1.0+aaaa");
  EXPECT_EQ(back.methods[1].code_version, "0.1.0+bbbb");
  EXPECT_EQ(back.methods[0].origin, "paper");
  EXPECT_EQ(back.methods[1].origin, "beyond-the-paper");
  EXPECT_EQ(nlohmann::json::parse(back.code), nlohmann::json::parse(r.code));
  // An origin no build knows is named.
  nlohmann::json j = nlohmann::json::parse(result_json(r));
  j["methods"]["fist"]["origin"] = "folklore";
  try {
    read_result(*task, {}, j, "runs/left/result.json");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("runs/left/result.json: method 'fist': origin 'folklore' is none of paper, "
                                         "authors, beyond-the-paper"),
              std::string::npos)
        << e.what();
  }
}

// The every-method table groups the methods by origin: the paper's, the authors' code's, then
// this project's beyond the paper, each named so.
TEST(Report, TheEveryMethodTableGroupsMethodsByOrigin) {
  const auto task = make_pointmaze_task();
  MethodResult anywhere = method("fist-anywhere", 280, 10, 1.0), fist = method("fist", 300, 10, 1.0),
               prior_ft = method("spirl-prior-ft", 900, 10, 0.1);
  anywhere.origin = "beyond-the-paper";
  fist.origin = "paper";
  prior_ft.origin = "authors";
  const std::string md = report_markdown(*task, {left_with({anywhere, fist, prior_ft})}, task->budget("quick"), "r.png",
                                         "replay");
  const size_t a = md.find("| left | fist | the paper's | 3 |"), b = md.find("| left | spirl-prior-ft | the authors' code | 3 |"),
               c = md.find("| left | fist-anywhere | beyond the paper | 3 |");
  ASSERT_NE(a, std::string::npos) << md;
  ASSERT_NE(b, std::string::npos) << md;
  ASSERT_NE(c, std::string::npos) << md;
  EXPECT_LT(a, b);
  EXPECT_LT(b, c);
}

// A held-out page sets each method's held-out numbers beside its development seeds' and marks
// where they differ beyond the seeds' spread; a method in one set only is left out.
TEST(Report, SetsHeldOutNumbersBesideTheDevelopmentSeedsAndMarksDifferencesBeyondTheSpread) {
  const auto task = make_pointmaze_task();
  const VariantResult heldout = left_with({method("fist", 300, 10, 0.9), method("bc", 500, 10, 0.5)});
  const VariantResult development = left_with({method("fist", 305, 10, 0.9), method("spirl", 400, 10, 0.8)});
  const std::string md = heldout_beside_development_markdown(*task, {heldout}, {development}, "replay");
  EXPECT_NE(md.find("### Held-out seeds beside the development seeds"), std::string::npos) << md;
  const std::string fist = line_of(md, "| left | fist |");
  EXPECT_NE(fist.find("300.0 +- 8.2 | 305.0 +- 8.2"), std::string::npos) << fist;
  EXPECT_NE(fist.find("within the spread"), std::string::npos) << fist;
  EXPECT_EQ(md.find("| left | bc |"), std::string::npos) << md;
  EXPECT_EQ(md.find("| left | spirl |"), std::string::npos) << md;
  const VariantResult moved = left_with({method("fist", 400, 10, 0.9)});
  const std::string far = line_of(heldout_beside_development_markdown(*task, {moved}, {development}, "replay"), "| left | fist |");
  EXPECT_NE(far.find("beyond the spread"), std::string::npos) << far;
  EXPECT_EQ(heldout_beside_development_markdown(*task, {heldout}, {}, "replay"), "");
}

}  // namespace fist
