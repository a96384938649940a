// `fist reproduce pointmaze`: the paper's PointMaze experiment end to end, with a results table.
#include <cstdio>
#include <filesystem>

#include "fist/cli/args.h"
#include "fist/cli/commands.h"
#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/experiments/pointmaze_report.h"
#include "fist/experiments/pointmaze_reproduction.h"

namespace fist::cli {
namespace {

std::string method_names() {
  std::string names;
  for (const auto& m : pointmaze_methods()) names += (names.empty() ? "" : ", ") + m.name;
  return names;
}

int pointmaze_command(const Argv& argv) {
  Args args("fist reproduce pointmaze [--region left|right|bottom|all] [--budget quick|paper] [options]",
            "Reproduces the paper's PointMaze results (Table 4) for FIST: offline data on the blocked maze, demos, "
            "skill and distance pretraining, fine-tuning, evaluation. Each stage is cached by its settings under "
            "--work-dir, so a rerun skips what is done; a results table (markdown) is written beside them.");
  args.option("region", "left", "left, right, bottom or all")
      .option("budget", "quick", "quick (minutes) or paper (the long setting)")
      .option("work-dir", "runs/pointmaze", "where stages and results go (<work-dir>/<budget>/<region>/...)")
      .option("seed", "0", "random seed of every stage")
      .option("threads", "1", "torch threads for training")
      .option("finetune", "all", "fine-tune all parameters (the paper) or only the inverse model (inverse)")
      .option("methods", "fist", "comma-separated methods, or all: " + method_names())
      .option("seeds", "3", "seeds per method (fine-tuning, method training, evaluation); data and pretraining shared")
      .flag("quiet", "no progress lines");
  if (!args.parse(argv)) return 0;
  std::vector<std::string> regions;
  if (args.str("region") == "all")
    regions = maze_region_names();
  else
    regions = {maze_region(args.str("region")).name};
  PointMazeReproductionOptions o;
  o.budget = pointmaze_budget(args.str("budget"));
  o.work_dir = args.str("work-dir") + "/" + o.budget.name;
  o.seed = args.seed("seed");
  o.threads = static_cast<int>(args.integer("threads"));
  o.finetune = args.str("finetune");
  if (o.finetune != "all" && o.finetune != "inverse")
    throw Error("--finetune must be all or inverse, got '" + o.finetune + "'");
  o.progress = !args.is_set("quiet");
  o.methods = parse_method_list(args.str("methods"));
  o.seeds = static_cast<int>(args.integer("seeds"));
  if (o.seeds < 1) throw Error("--seeds must be at least 1, got " + args.str("seeds"));
  std::vector<PointMazeRegionResult> results;
  for (const auto& r : regions) {
    o.region = r;
    results.push_back(reproduce_pointmaze_region(o));
  }
  const std::string md = pointmaze_results_markdown(results, o.budget);
  const std::string path = o.work_dir + "/results_" + args.str("region") +
                           (o.finetune == "all" ? "" : "_finetune-" + o.finetune) + ".md";
  write_text_atomically(path, md);
  std::printf("%s\nwritten to %s (per-region details: result.json and <method>/seed<k>/eval*.json|csv, rollouts*.png in %s/<region>/)\n",
              md.c_str(), path.c_str(), o.work_dir.c_str());
  return 0;
}

int pointmaze_report_command(const Argv& argv) {
  Args args("fist report pointmaze [--work-dir DIR] [--budget quick|paper] [--out-dir DIR]",
            "Builds the results page of `fist reproduce pointmaze` from the result.json of every region found under "
            "<work-dir>/<budget>/: results.md (every method beside the paper's numbers, the paper's claims checked) "
            "and results.png (normalised score per region and method, as the paper's figure 4).");
  args.option("work-dir", "runs/pointmaze", "the --work-dir of fist reproduce pointmaze")
      .option("budget", "quick", "the budget whose results to report")
      .option("out-dir", "", "where results.md and results.png go (default <work-dir>/<budget>)")
      .option("starts", "demos", "the starts the bar chart shows: demos or random")
      .option("regions", "", "comma-separated regions to report (default: every region with a result.json)")
      .option("finetune", "all", "which runs to report: those of --finetune all (the paper) or inverse");
  if (!args.parse(argv)) return 0;
  const PointMazeBudget budget = pointmaze_budget(args.str("budget"));
  const std::string dir = args.str("work-dir") + "/" + budget.name;
  const std::string finetune = args.str("finetune");
  if (finetune != "all" && finetune != "inverse")
    throw Error("--finetune must be all or inverse, got '" + finetune + "'");
  const std::string out =
      args.str("out-dir").empty() ? pointmaze_results_dir(dir, finetune) : args.str("out-dir");
  if (args.str("starts") != "demos" && args.str("starts") != "random")
    throw Error("--starts must be demos or random, got '" + args.str("starts") + "'");
  std::vector<std::string> regions;
  for (size_t b = 0, e; b < args.str("regions").size(); b = e + 1) {
    e = std::min(args.str("regions").find(',', b), args.str("regions").size());
    regions.push_back(args.str("regions").substr(b, e - b));
  }
  const auto results = read_pointmaze_results(dir, regions, finetune);
  std::filesystem::create_directories(out);
  render_pointmaze_report_png(results, args.str("starts") == "demos", out + "/results.png");
  const std::string md = pointmaze_report_markdown(results, budget, "results.png");
  write_text_atomically(out + "/results.md", md);
  std::printf("%s\nwritten to %s/results.md and %s/results.png\n", md.c_str(), out.c_str(), out.c_str());
  return 0;
}

}  // namespace

int report_command(const Argv& argv) {
  return dispatch("fist report", {{"pointmaze", "the PointMaze results page", pointmaze_report_command}}, argv);
}

int reproduce_command(const Argv& argv) {
  return dispatch("fist reproduce", {{"pointmaze", "the paper's PointMaze experiment (Table 4)", pointmaze_command}},
                  argv);
}

}  // namespace fist::cli
