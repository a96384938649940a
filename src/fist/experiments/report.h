#pragma once
// The results page of a task's comparison, generated from the result.json files that
// `fist reproduce <task>` leaves in each variant's directory: the tables of results_markdown, a
// check of the paper's claims against our numbers (where they disagree, the page says so), and one
// PNG bar chart of the task's normalised chart metric, as the paper's figures.
#include <map>
#include <string>
#include <vector>

#include "fist/experiments/reproduction.h"

namespace fist {

// Reads the result.json of each variant that has one (the task's order) under
// <budget_dir>/<variant>/ (results_dir for the fine-tuning mode `finetune` and epochs
// `finetune_epochs`, 0 for the budget's). `variants` empty:
// every variant found; otherwise only those, and each must have its file. Throws fist::Error
// naming the file when one is missing or unreadable.
std::vector<VariantResult> read_results(const Task& task, const std::string& budget_dir,
                                        const std::vector<std::string>& variants = {},
                                        const std::string& finetune = "all", int finetune_epochs = 0,
                                        const std::string& seed_set = "dev");

// Throws fist::Error naming the versions (and a method each made) when `results` come from more
// than one code version (results.h, code_versions), unless `allow_mixed`: one page, one code.
// `where` names the folder the results were read from.
void check_code_versions(const std::vector<VariantResult>& results, bool allow_mixed, const std::string& where);

// The data options (`fist reproduce --data-...`) every one of `results` was made with. Throws
// fist::Error naming two result files when they differ: one page describes one data set.
std::map<std::string, double> common_data_options(const std::vector<VariantResult>& results);

// The page's markdown; `png_name` is the picture's file name as the page links it, `protocol` the
// protocol the chart shows.
// The section of a held-out page that sets each method's held-out numbers (`heldout`) beside its
// development seeds' (`development`, the same variants' runs on seeds 0, ...) under `protocol`,
// every metric, marking where the two differ beyond the seeds' spread (the two standard deviations
// added). Methods or variants in only one of them are left out; "" when none is in both.
std::string heldout_beside_development_markdown(const Task& task, const std::vector<VariantResult>& heldout,
                                                const std::vector<VariantResult>& development,
                                                const std::string& protocol);
std::string report_markdown(const Task& task, const std::vector<VariantResult>& results, const Budget& budget,
                            const std::string& png_name, const std::string& protocol);
// docs/methods.md: every task's methods grouped by origin, each with its one-line description, as
// `fist methods --markdown` prints it.
std::string methods_markdown(const std::vector<const Task*>& tasks);

// The bar chart: one group per variant, one bar per method (mean across seeds of the normalised
// chart metric, error bar the std), under `protocol`.
void render_report_png(const Task& task, const std::vector<VariantResult>& results, const std::string& protocol,
                       const std::string& path);

// The paper's number for (variant, method, metric), or null.
const PaperNumber* paper_number(const std::vector<PaperNumber>& numbers, const std::string& variant,
                                const std::string& method, const std::string& metric);

}  // namespace fist
