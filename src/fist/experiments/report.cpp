#include "fist/experiments/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"
#include "fist/evaluation/bar_chart.h"

namespace fist {
namespace {

std::string format(double value, int decimals) {
  char s[64];
  std::snprintf(s, sizeof s, "%.*f", decimals, value);
  return s;
}
std::string format(double value, double spread, int decimals) {
  return format(value, decimals) + " +- " + format(spread, decimals);
}

std::string paper_text(const std::vector<PaperNumber>& numbers, const std::string& variant, const std::string& method,
                       const std::string& metric) {
  const PaperNumber* p = paper_number(numbers, variant, method, metric);
  if (!p) return "-";
  return p->spread < 0 ? format(p->value, 2) : format(p->value, p->spread, 2);
}

size_t protocol_index(const Task& task, const std::string& protocol) {
  const auto protocols = task.protocols();
  std::string known;
  for (size_t p = 0; p < protocols.size(); ++p) {
    if (protocols[p].name == protocol) return p;
    known += (known.empty() ? "" : ", ") + protocols[p].name;
  }
  throw UsageError("unknown protocol '" + protocol + "' of " + task.title() + " (expected one of: " + known + ")");
}

// "k/n": starts solved in every run over all seeds, of all seeds' starts.
std::string solved_text(const MethodResult& m, size_t protocol) {
  int solved = 0, starts = 0;
  for (const auto& s : m.per_seed) {
    if (s.at(protocol).solved_starts < 0) return "-";
    solved += s.at(protocol).solved_starts;
    starts += s.at(protocol).starts;
  }
  return std::to_string(solved) + "/" + std::to_string(starts);
}

// "the paper's", ... for an origin_name; "-" for a method of a file that records none.
std::string origin_text(const std::string& origin) {
  return origin.empty() ? "-" : origin_label(origin_named(origin, "origin"));
}

// The code the results came from, as result.json recorded it: one version, its build type and
// BLAS; or, on a page of mixed versions, which methods each version made.
std::string code_text(const std::vector<VariantResult>& results) {
  const auto versions = code_versions(results);
  if (versions.size() > 1) {
    std::string text = "Code: mixed versions (`fist report --mixed-versions`):";
    for (size_t i = 0; i < versions.size(); ++i) {
      text += std::string(i ? ";" : "") + " `" + versions[i].first + "` made ";
      for (size_t k = 0; k < versions[i].second.size(); ++k) text += (k ? ", " : "") + versions[i].second[k];
    }
    return text + ".";
  }
  std::vector<std::string> builds;
  for (const auto& r : results) {
    if (r.code.empty()) continue;
    const auto code = nlohmann::json::parse(r.code);
    const std::string b = code.value("build_type", "?") + " build, BLAS " + code.value("blas", "?") +
                          (code.contains("cpu") ? ", CPU " + code.value("cpu", "?") : std::string()) +
                          (code.contains("kernels") ? ", kernel settings " + code.value("kernels", "?") : std::string());
    if (std::find(builds.begin(), builds.end(), b) == builds.end()) builds.push_back(b);
  }
  std::string text = "Code: fist `" + versions.front().first + "`";
  for (size_t i = 0; i < builds.size(); ++i) text += (i ? "; " : " (") + builds[i];
  return text + (builds.empty() ? "." : ").");
}

// Whether `a` is better than `b` under `spec`.
bool better(const MetricSpec& spec, double a, double b) { return spec.higher_is_better ? a > b : a < b; }

}  // namespace

const PaperNumber* paper_number(const std::vector<PaperNumber>& numbers, const std::string& variant,
                                const std::string& method, const std::string& metric) {
  for (const auto& n : numbers)
    if (n.variant == variant && n.method == method && n.metric == metric) return &n;
  return nullptr;
}

namespace {

// "every start runs 10 times", or per protocol where their runs differ.
std::string runs_text(const std::vector<EvaluationProtocol>& protocols, const Budget& budget) {
  const auto times = [](int n) { return n == 1 ? std::string("once") : std::to_string(n) + " times"; };
  bool same = true;
  for (const auto& p : protocols) same = same && protocol_runs(p, budget) == protocol_runs(protocols.front(), budget);
  if (same) return "every start runs " + times(protocol_runs(protocols.front(), budget));
  std::string text;
  for (size_t p = 0; p < protocols.size(); ++p)
    text += std::string(p == 0 ? "every start of " : ", of ") + protocols[p].label + " runs " +
            times(protocol_runs(protocols[p], budget));
  return text;
}

}  // namespace

std::string results_markdown(const Task& task, const std::vector<VariantResult>& results, const Budget& budget) {
  const auto metrics = task.metrics();
  const auto protocols = task.protocols();
  const auto paper = task.paper_numbers();
  const std::string kind = task.variant_kind();
  const bool has_reference = !results.empty() && !results.front().reference_name.empty();
  std::string md = "| " + kind + " | starts | method |";
  std::string rule = "|---|---|---|";
  for (const auto& m : metrics) {
    md += " " + m.label + " (ours) | " + m.label + " (paper) |";
    rule += "---|---|";
  }
  if (has_reference) {
    md += " " + results.front().reference_name + " " + metrics.front().label + " |";
    rule += "---|";
  }
  const bool has_solved = !results.empty() && !results.front().methods.empty() &&
                          results.front().methods.front().per_seed.front().front().solved_starts >= 0;
  if (has_solved) {
    md += " starts solved in every run |";
    rule += "---|";
  }
  md += " wall time of the last run |\n" + rule + "---|\n";
  for (const auto& r : results) {
    const MethodResult& shown = r.methods.front();
    for (size_t p = 0; p < protocols.size(); ++p) {
      md += "| " + r.variant + " | " + protocols[p].label + " | " + shown.method + " |";
      for (size_t q = 0; q < metrics.size(); ++q) {
        const AcrossSeeds& a = shown.across(p, q);
        md += " " + format(a.mean, a.std, metrics[q].decimals) + " | " +
              paper_text(paper, r.variant, shown.method, metrics[q].name) + " |";
      }
      if (has_reference) md += " " + format(r.reference.at(p).metrics.front().mean, 2) + " |";
      if (has_solved) md += " " + solved_text(shown, p) + " |";
      md += " " + format(r.wall_seconds, 0) + " s |\n";
    }
  }
  md += "\nBudget `" + budget.name + "`: " +
        (budget.data.empty() ? std::to_string(budget.transitions) + " offline transitions" : budget.data) + ", " +
        std::to_string(budget.skill_steps) + " skill pretraining steps, " + std::to_string(budget.distance_steps) +
        " distance steps, fine-tuning " + std::to_string(static_cast<int>(budget.finetune_epochs)) +
        " epochs over the demos' windows (batch 128" +
        (budget.finetune_lr_schedule == "cosine" ? std::string(", the rate annealed to 0 along a cosine") : std::string()) +
        "); " + runs_text(protocols, budget) + ", capped at " + std::to_string(budget.max_steps) + " steps. ";
  bool drawn = false;
  for (const auto& p : protocols) {
    md += p.description + " ";
    drawn = drawn || p.drawn;
  }
  if (drawn)
    md += "A drawn protocol draws " + std::to_string(budget.eval_starts) +
          " new starts for every evaluation seed (every method of a seed meets the same ones). ";
  md += "The table shows the first method: the mean across seeds +- the standard deviation of the seeds' means";
  if (has_reference) md += "; the " + results.front().reference_name + " ran from the same starts";
  if (has_solved) md += "; a start is solved when it succeeds in every run (all seeds' starts counted)";
  md += "; the wall time is that of the last `fist reproduce` run of the " + kind +
        ", cached stages taking no time. Per-start results: per_start.csv beside result.json, and each "
        "method's starts.csv and rollouts picture.\n\n" + code_text(results) + "\n";

  bool several = false;
  for (const auto& r : results) several = several || r.methods.size() > 1 || r.methods.front().seeds.size() > 1;
  if (!several) return md;
  md += "\n### Every method (mean +- std across seeds)\n\n| " + kind + " | method | origin | seeds |";
  rule = "|---|---|---|---|";
  for (const auto& p : protocols)
    for (const auto& m : metrics) {
      md += " " + m.label + ", " + p.label + " |";
      rule += "---|";
    }
  for (const auto& m : metrics) {
    md += " paper " + m.label + " |";
    rule += "---|";
  }
  if (has_solved) {
    md += " solved starts, " + protocols.front().label + " |";
    rule += "---|";
  }
  md += " time |\n" + rule + "---|\n";
  for (const auto& r : results) {
    // Grouped by origin (the paper's, the authors' code, beyond the paper, unrecorded), each group in
    // the run's order.
    std::vector<const MethodResult*> grouped;
    for (const char* origin : {"paper", "authors", "beyond-the-paper", ""})
      for (const auto& m : r.methods)
        if (m.origin == origin) grouped.push_back(&m);
    for (const MethodResult* shown_method : grouped) {
      const MethodResult& m = *shown_method;
      md += "| " + r.variant + " | " + m.method + " | " + origin_text(m.origin) + " | " + std::to_string(m.seeds.size()) +
            " |";
      for (size_t p = 0; p < protocols.size(); ++p)
        for (size_t q = 0; q < metrics.size(); ++q)
          md += " " + format(m.across(p, q).mean, m.across(p, q).std, metrics[q].decimals) + " |";
      for (const auto& q : metrics) md += " " + paper_text(paper, r.variant, m.method, q.name) + " |";
      if (has_solved) md += " " + solved_text(m, 0) + " |";
      md += " " + (m.seconds > 0 ? std::to_string(std::lround(m.seconds)) + " s" : std::string("-")) + " |\n";
    }
  }
  md += "\nPaper: " + task.paper_table() + "; '-' where the paper reports no " + task.title() +
        " number for that method. Origin: the paper's experiments, a configuration of the authors' released code, or "
        "this project's research beyond the paper. Time: what the run that produced the method's numbers spent on it, each seed's "
        "training and evaluation (and any shared stage it was the first to need) added up; with --jobs, seeds ran "
        "at once, so more than the wall time.\n";
  return md;
}

std::vector<VariantResult> read_results(const Task& task, const std::string& budget_dir,
                                        const std::vector<std::string>& variants, const std::string& finetune,
                                        int finetune_epochs, const std::string& seed_set) {
  std::vector<std::string> order;
  for (const auto& m : task_method_list(task)) order.push_back(m.name);
  std::vector<VariantResult> results;
  const std::string again = " (run fist reproduce " + task.name() + results_options(finetune, finetune_epochs, seed_set) + " first)";
  for (const auto& variant : variants.empty() ? task.variants() : variants) {
    task.check_variant(variant);
    const std::string path = results_dir(budget_dir + "/" + variant, finetune, finetune_epochs, seed_set) + "/result.json";
    if (!std::filesystem::exists(path)) {
      if (variants.empty()) continue;
      throw Error(path + ": not found" + again);
    }
    results.push_back(read_result(task, order, path));
  }
  if (results.empty())
    throw Error(budget_dir + ": no " + results_dir("<" + task.variant_kind() + ">", finetune, finetune_epochs, seed_set) +
                "/result.json found" + again);
  return results;
}

void check_code_versions(const std::vector<VariantResult>& results, bool allow_mixed, const std::string& where) {
  const auto versions = code_versions(results);
  if (versions.size() < 2 || allow_mixed) return;
  std::string listed;
  for (const auto& [version, made] : versions)
    listed += (listed.empty() ? "" : "; ") + ("'" + version + "' (" + made.front() +
                                               (made.size() > 1 ? " and " + std::to_string(made.size() - 1) + " more" : "") + ")");
  throw Error("the result.json files under " + where + " come from " + std::to_string(versions.size()) +
              " code versions: " + listed +
              ". Rerun the older ones with this build, or pass --mixed-versions to put them on one page, named there");
}

std::map<std::string, double> common_data_options(const std::vector<VariantResult>& results) {
  std::map<std::string, double> options;
  for (size_t i = 0; i < results.size(); ++i) {
    const auto these = data_options_of_settings(results[i].budget_settings);
    if (i == 0) {
      options = these;
    } else if (these != options) {
      const auto text = [](const std::map<std::string, double>& o) {
        std::string t;
        for (const auto& [name, value] : o) t += (t.empty() ? "" : " ") + ("--" + name + " " + data_option_text(value));
        return t.empty() ? std::string("the default data") : t;
      };
      throw Error(results[i].directory + "/result.json was made on other data (" + text(these) + ") than " +
                  results[0].directory + "/result.json (" + text(options) +
                  "): report each data set on a page of its own (its own work directory)");
    }
  }
  return options;
}

std::string report_markdown(const Task& task, const std::vector<VariantResult>& results, const Budget& budget,
                            const std::string& png_name, const std::string& protocol) {
  const size_t shown = protocol_index(task, protocol);
  const auto metrics = task.metrics();
  const auto protocols = task.protocols();
  const auto paper = task.paper_numbers();
  const MetricSpec& chart = metrics.at(metric_index(metrics, task.chart_metric()));
  std::string md = "# " + task.title() + ": FIST, baselines and ablations\n\nGenerated by `fist report " + task.name() +
                   "` from the result.json files of `fist reproduce " + task.name() + " --budget " + budget.name +
                   results_options(results.front().finetune, budget.finetune_epochs == task.budget(budget.name).finetune_epochs
                                                                  ? 0
                                                                  : static_cast<int>(budget.finetune_epochs),
                                   results.front().seed_set) +
                   "`.\n\n";
  if (results.front().seed_set == "heldout")
    md += "Held-out seeds: fine-tuning, the methods' own training and the evaluation starts ran on seeds " +
          std::to_string(kHeldoutSeedOffset) + " and up, which no choice of a method or setting was made on; the data, "
          "demos and pretraining are the development runs'.\n\n";
  if (results.front().finetune == "inverse")
    md += "Fine-tuning `inverse`: on the demos, only the skill priors (FIST's inverse model q(z | s_t, s_t+H), SPiRL's "
          "p(z | s)) are fine-tuned; the skill encoder and decoder keep their pretrained weights. BC and Goal-BC have "
          "no prior and fine-tune every parameter either way.\n\n";
  md += results_markdown(task, results, budget);
  md += "\n![normalised score](" + png_name + ")\n\nNormalised " + chart.label + ", " + protocols[shown].label +
        " (as the paper's figures: " + format(chart.normalise_from, 0) + " maps to 0, " + format(chart.normalise_to, 0) +
        " to 1); bars are the mean across seeds, error bars their standard deviation.\n";

  // The paper's claims, checked against our numbers under the protocol shown.
  md += "\n### Against the paper (" + protocols[shown].label + ")\n\n";
  const size_t c = metric_index(metrics, chart.name);
  for (const auto& r : results) {
    const MethodResult* fist = r.find("fist");
    // Where the paper has FIST better than a baseline on the chart metric: do we?
    for (const auto& m : r.methods) {
      if (!fist || m.method == "fist") continue;
      const PaperNumber* pf = paper_number(paper, r.variant, "fist", chart.name);
      const PaperNumber* pb = paper_number(paper, r.variant, m.method, chart.name);
      if (!pf || !pb || !better(chart, pf->value, pb->value)) continue;
      const AcrossSeeds a = fist->across(shown, c), b = m.across(shown, c);
      // "as the paper found" only where the gap is beyond the spread across seeds.
      const bool ahead = better(chart, a.mean, b.mean);
      const bool clearly = ahead && std::fabs(a.mean - b.mean) > a.std + b.std;
      md += "- " + r.variant + ": FIST " + chart.label + " " + format(a.mean, a.std, chart.decimals) + " vs " + m.method +
            " " + format(b.mean, b.std, chart.decimals) + ": " +
            (clearly ? "FIST ahead beyond the spread across seeds, as the paper found"
                     : ahead ? "FIST ahead, but within the spread across seeds: not shown"
                             : "FIST is not ahead, which disagrees with the paper") +
            "\n";
    }
    // Every number of ours far from the paper's.
    for (const auto& m : r.methods) {
      for (size_t q = 0; q < metrics.size(); ++q) {
        const PaperNumber* p = paper_number(paper, r.variant, m.method, metrics[q].name);
        if (!p) continue;
        const AcrossSeeds ours = m.across(shown, q);
        const double scale = std::fabs(metrics[q].normalise_to - metrics[q].normalise_from);
        if (std::fabs(ours.mean - p->value) <= 0.1 * scale) continue;
        const bool ours_better = better(metrics[q], ours.mean, p->value);
        md += "- " + r.variant + ", " + m.method + ": " + metrics[q].label + " " +
              format(ours.mean, metrics[q].decimals) + " against the paper's " + format(p->value, 2) + ": " +
              (ours_better ? "better than the paper's" : "worse than the paper's") +
              (m.method == "fist" ? "" : ours_better ? " (a stronger baseline weakens the paper's claim)" : "") + "\n";
      }
    }
  }
  md += task.paper_checks(results);
  return md;
}

std::string heldout_beside_development_markdown(const Task& task, const std::vector<VariantResult>& heldout,
                                                const std::vector<VariantResult>& development,
                                                const std::string& protocol) {
  const size_t shown = protocol_index(task, protocol);
  const auto metrics = task.metrics();
  std::string rows;
  int beyond = 0;
  for (const auto& h : heldout) {
    const auto d = std::find_if(development.begin(), development.end(),
                                [&](const VariantResult& r) { return r.variant == h.variant; });
    if (d == development.end()) continue;
    for (const auto& m : h.methods) {
      const MethodResult* dm = d->find(m.method);
      if (!dm) continue;
      rows += "| " + h.variant + " | " + m.method + " |";
      std::string marks;
      for (size_t q = 0; q < metrics.size(); ++q) {
        const AcrossSeeds a = m.across(shown, q), b = dm->across(shown, q);
        rows += " " + format(a.mean, a.std, metrics[q].decimals) + " | " + format(b.mean, b.std, metrics[q].decimals) + " |";
        if (std::fabs(a.mean - b.mean) > a.std + b.std) {
          marks += (marks.empty() ? "" : ", ") + metrics[q].label;
          ++beyond;
        }
      }
      rows += " " + (marks.empty() ? std::string("within the spread") : "**" + marks + " beyond the spread**") + " |\n";
    }
  }
  if (rows.empty()) return "";
  std::string md = "\n### Held-out seeds beside the development seeds (" + task.protocols()[shown].label + ")\n\n| " +
                   task.variant_kind() + " | method |";
  std::string rule = "|---|---|";
  for (const auto& m : metrics) {
    md += " " + m.label + ", held-out | " + m.label + ", development |";
    rule += "---|---|";
  }
  md += " difference |\n" + rule + "---|\n" + rows;
  md += "\nThe same data, demos and pretraining; the seeds of fine-tuning, the methods' own training and the "
        "evaluation starts differ. Mean +- standard deviation across each set's seeds; beyond the spread: the means "
        "differ by more than the two standard deviations added (" +
        std::to_string(beyond) + (beyond == 1 ? " number" : " numbers") + ").\n";
  return md;
}

void render_report_png(const Task& task, const std::vector<VariantResult>& results, const std::string& protocol,
                       const std::string& path) {
  const size_t shown = protocol_index(task, protocol);
  const auto metrics = task.metrics();
  const size_t c = metric_index(metrics, task.chart_metric());
  const MetricSpec& chart = metrics[c];
  BarChartOptions o;
  o.title = task.title() + ": normalised " + chart.label + ", " + task.protocols()[shown].label;
  o.y_label = "normalised " + chart.label;
  for (const auto& r : results)
    for (const auto& m : r.methods)
      if (std::find(o.series.begin(), o.series.end(), m.method) == o.series.end()) o.series.push_back(m.method);
  std::vector<BarGroup> groups;
  for (const auto& r : results) {
    BarGroup g;
    g.label = r.variant;
    for (const auto& name : o.series) {
      const MethodResult* m = r.find(name);
      if (!m) {
        g.values.push_back(std::numeric_limits<double>::quiet_NaN());
        g.errors.push_back(0);
        continue;
      }
      const AcrossSeeds& a = m->across(shown, c);
      g.values.push_back(chart.normalised(a.mean));
      g.errors.push_back(a.std / std::fabs(chart.normalise_to - chart.normalise_from));
    }
    groups.push_back(g);
  }
  render_bar_chart_png(groups, o, path);
}

std::string methods_markdown(const std::vector<const Task*>& tasks) {
  std::string md =
      "# Methods\n\n"
      "Every method `fist reproduce <task> --methods NAME,...` runs, by task, with where it comes from: "
      "the paper's (its method, baselines and ablations), the authors' code (a configuration of their "
      "released code that the paper does not describe), or beyond the paper (this project's research "
      "variants, never the headline's method). Generated from the method registry by "
      "`fist methods --markdown`; a test holds this page to it.\n";
  for (const Task* task : tasks) {
    const std::vector<Method> methods = task_method_list(*task);
    md += "\n## " + task->title() + " (`fist reproduce " + task->name() + "`)\n\n";
    md += "| method | origin | what it is |\n|---|---|---|\n";
    for (const auto origin : {MethodOrigin::Paper, MethodOrigin::Authors, MethodOrigin::BeyondThePaper})
      for (const Method& m : methods)
        if (m.origin == origin) {
          std::string description = m.description;
          for (size_t i = 0; (i = description.find('|', i)) != std::string::npos; i += 2) description.replace(i, 1, "\\|");
          md += "| `" + m.name + "` | " + origin_label(origin) + " | " + description + " |\n";
        }
  }
  return md;
}

}  // namespace fist
