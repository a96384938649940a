// `fist reproduce <task>` and `fist report <task>`, one of each for every registered task: the
// paper's experiment end to end with a results table, and the results page from its result files.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

#include "fist/cli/args.h"
#include "fist/cli/commands.h"
#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/portable_kernels.h"
#include "fist/experiments/experiment_spec.h"
#include "fist/experiments/report.h"
#include "fist/tasks/registry.h"
#include "fist/training/data_parallel_settings.h"

namespace fist::cli {
namespace {

std::string joined(const std::vector<std::string>& names, const std::string& separator) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : separator) + n;
  return s;
}

// "the paper's: fist, spirl, ...; the authors' code: ...; beyond the paper: ...".
std::string methods_by_origin(const Task& task) {
  std::string text;
  for (const auto origin : {MethodOrigin::Paper, MethodOrigin::Authors, MethodOrigin::BeyondThePaper}) {
    std::vector<std::string> names;
    for (const auto& m : task_method_list(task))
      if (m.origin == origin) names.push_back(m.name);
    if (!names.empty()) text += (text.empty() ? "" : "; ") + std::string(origin_label(origin)) + ": " + joined(names, ", ");
  }
  return text;
}

std::vector<std::string> split_list(const std::string& list) {
  std::vector<std::string> items;
  for (size_t b = 0, e; b < list.size(); b = e + 1) {
    e = std::min(list.find(',', b), list.size());
    items.push_back(list.substr(b, e - b));
  }
  return items;
}

// --finetune-epochs: 0 when unset or the budget's own (results then stay where the budget's go).
int finetune_epochs_option(const Args& args, const Budget& budget) {
  if (args.str("finetune-epochs").empty()) return 0;
  const int64_t epochs = args.integer("finetune-epochs");
  if (epochs < 1) throw UsageError("--finetune-epochs must be at least 1, got " + args.str("finetune-epochs"));
  return epochs == static_cast<int64_t>(budget.finetune_epochs) ? 0 : static_cast<int>(epochs);
}

// --seed-set, checked as first_seed_of checks it.
std::string seed_set_option(const Args& args) {
  try {
    first_seed_of(args.str("seed-set"), 0);
  } catch (const Error& e) {
    throw UsageError(std::string("--seed-set: ") + e.what());
  }
  return args.str("seed-set");
}

std::string check_finetune(const std::string& finetune) {
  if (finetune != "all" && finetune != "inverse")
    throw UsageError("--finetune must be all or inverse, got '" + finetune + "'");
  return finetune;
}

// The experiment the flags describe (every variant's but for o.variant).
ReproductionOptions options_from_flags(const Task& task, const Args& args) {
  ReproductionOptions o;
  std::map<std::string, double> data_options;
  for (const auto& option : task.data_options())
    if (!args.str(option.name).empty())
      try {
        data_options[option.name] = parse_data_option(option, args.str(option.name), "--" + option.name);
      } catch (const Error& e) {
        throw UsageError(e.what());
      }
  o.budget = with_data_options(task.budget(args.str("budget")), data_options);
  o.work_dir = args.str("work-dir") + "/" + o.budget.name;
  o.seed = args.seed("seed");
  o.threads = static_cast<int>(args.integer("threads"));
  o.finetune = check_finetune(args.str("finetune"));
  o.finetune_epochs = finetune_epochs_option(args, o.budget);
  o.progress = !args.is_set("quiet");
  o.methods = parse_method_list(task_method_list(task), args.str("methods"));
  o.seeds = static_cast<int>(args.integer("seeds"));
  o.seed_set = seed_set_option(args);
  o.demos_file = args.str("demos");
  o.jobs = static_cast<int>(args.integer("jobs"));
  if (o.seeds < 1) throw UsageError("--seeds must be at least 1, got " + args.str("seeds"));
  if (!args.str("starts").empty()) o.budget.eval_starts = static_cast<int>(args.integer("starts"));
  if (!args.str("runs").empty()) o.budget.eval_runs = static_cast<int>(args.integer("runs"));
  if (o.budget.eval_starts < 1 || o.budget.eval_runs < 1)
    throw UsageError("--starts and --runs must be at least 1, got " + std::to_string(o.budget.eval_starts) + " and " +
                     std::to_string(o.budget.eval_runs));
  return o;
}

// An experiment file: experiment.json beside a result.json, or a result.json (its "experiment").
ReproductionOptions read_experiment_file(const Task& task, const std::string& path) {
  const std::string text = read_text_file(path);
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_discarded() && j.is_object() && j.contains("experiment") && j.contains("methods"))
    return experiment_from_json(task, j.at("experiment").dump(), path + " (its experiment)");
  return experiment_from_json(task, text, path);
}

}  // namespace

std::optional<std::vector<VariantResult>> reproduce(const Task& task, const Argv& argv) {
  const std::string kind = task.variant_kind();
  Args args("fist reproduce " + task.name() + " [--" + kind + " " + joined(task.variants(), "|") + "|all] [--budget " +
                joined(task.budget_names(), "|") + "] [options]",
            "Reproduces the paper's " + task.title() + " results (" + task.paper_table() +
                "): offline data, demos, skill and distance pretraining, fine-tuning, evaluation of every method. "
                "Each stage is cached by its settings under --work-dir, so a rerun skips what is done; a results "
                "table (markdown) is written beside them.");
  args.option(kind, task.variants().front(), joined(task.variants(), ", ") + " or all")
      .option("budget", "quick", "quick (minutes), paper (the long setting) or smoke (seconds; numbers mean nothing)")
      .option("work-dir", "runs/" + task.name(), "where stages and results go (<work-dir>/<budget>/<" + kind + ">/...)")
      .option("seed", "0", "random seed of every stage")
      .option("threads", "1", "torch threads for training")
      .option("finetune", "all", "fine-tune all parameters (the paper) or only the priors (inverse)")
      .option("finetune-epochs", "",
              "epochs of skill fine-tuning over the demos' windows (default: the budget's); other epochs than the "
              "budget's keep their results in <" + kind + ">/finetune-epochs-<N>, beside the shared stages")
      .option("methods", "fist", "comma-separated methods, or all (what each is: docs/methods.md, fist methods). " +
                                     methods_by_origin(task))
      .option("seeds", "3", "seeds per method (fine-tuning, method training, evaluation); data and pretraining shared")
      .option("seed-set", "dev",
              "dev: seeds --seed, --seed + 1, ... (those the methods were designed on); heldout: --seed + 100, ... "
              "(never used to choose anything), results in <" + kind + ">/heldout beside the shared stages",
              "dev|heldout")
      .option("starts", "", "start states a drawn protocol draws per evaluation seed (default: the budget's)")
      .option("runs", "", "runs of every start (default: the budget's)")
      .option("demos", "", "a demo file of your own (D4RL layout) instead of the generated demos; one " + kind + " only")
      .option("jobs", "1",
              "processes running the seeds at once (each seed on one of them, the same results as one process; "
              "shared stages trained once)")
      .option("experiment", "",
              "an experiment file instead of the flags that decide the results: experiment.json beside a result.json, "
              "or a result.json (the experiment that wrote it)", "FILE")
      .option("worker-seeds", "", "internal (set by --jobs): run only these comma-separated seeds, as a worker")
      .option("worker-result", "", "internal (set by --jobs): where a worker writes its results", "FILE")
      .flag("portable-kernels",
            "compute with kernels every x86-64 CPU with AVX2 has (OpenBLAS Haswell, ATen AVX2, one BLAS thread), so "
            "that another CPU gives the same numbers; fist restarts itself with them, recorded in result.json")
      .flag("quiet", "no progress lines");
  for (const auto& o : task.data_options()) args.option(o.name, "", o.help);
  if (!args.parse(argv)) return std::nullopt;
  // The fist command restarts itself with them (main.cpp); a process that cannot (Python's) is told how.
  if (args.is_set("portable-kernels") && !portable_kernels_in_effect()) {
    throw UsageError("--portable-kernels takes effect only in a process started with " + portable_kernel_settings_text() +
                     " (the fist command restarts itself so; from Python set them before starting it)");
  }
  // Every process would run the whole pipeline and write the same files.
  if (const auto parallel = data_parallel_settings_from_environment(); parallel.world_size > 1)
    throw Error("fist reproduce runs as one process, but the environment makes this rank " +
                std::to_string(parallel.rank) + " of " + std::to_string(parallel.world_size) +
                " (WORLD_SIZE or a Slurm step's SLURM_NTASKS): train data-parallel with `fist train skills` or "
                "`fist train distance`, or unset the variables");
  if (!args.str("demos").empty() && args.str(kind) == "all")
    throw UsageError("--demos holds the demos of one " + kind + ": name it with --" + kind + " instead of all");
  std::vector<std::string> variants = task.variants();
  ReproductionOptions o;
  if (!args.str("experiment").empty()) {
    // The experiment's file holds every setting that decides the results.
    std::vector<std::string> flags = {kind,    "budget", "work-dir", "seed",   "threads", "finetune", "finetune-epochs",
                                      "methods", "seeds", "seed-set", "starts",  "runs",   "demos"};
    for (const auto& option : task.data_options()) flags.push_back(option.name);
    for (const auto& flag : flags)
      if (args.given(flag))
        throw UsageError("--" + flag + " beside --experiment: the experiment file sets it (edit the file instead)");
    o = read_experiment_file(task, args.str("experiment"));
    if (args.given("jobs")) o.jobs = static_cast<int>(args.integer("jobs"));
    if (args.is_set("quiet")) o.progress = false;
    variants = {o.variant};
  } else {
    if (args.str(kind) != "all") variants = {task.variant_named(args.str(kind))};
    o = options_from_flags(task, args);
  }
  if (o.jobs < 1) throw UsageError("--jobs must be at least 1, got " + std::to_string(o.jobs));
  if (!args.str("worker-seeds").empty()) {
    for (const auto& item : split_list(args.str("worker-seeds"))) {
      try {
        size_t used = 0;
        const unsigned long long seed = std::stoull(item, &used);
        if (used != item.size()) throw std::invalid_argument(item);
        o.worker_seeds.push_back(seed);
      } catch (const std::exception&) {
        throw UsageError("--worker-seeds: '" + item + "' is not a seed (a non-negative integer)");
      }
    }
    o.worker_result = args.str("worker-result");
    if (o.worker_result.empty()) throw UsageError("--worker-seeds needs --worker-result FILE");
    if (variants.size() != 1) throw UsageError("--worker-seeds runs one " + kind + ": name it with --" + kind);
  }
  // A worker runs the experiment's file for some seeds.
  o.worker_command = [&task](const std::string& experiment_file, const std::vector<uint64_t>& seeds,
                             const std::string& result_file) {
    return std::vector<std::string>{std::filesystem::read_symlink("/proc/self/exe").string(),
                                    "reproduce", task.name(), "--experiment", experiment_file,
                                    "--worker-seeds", seed_list(seeds), "--worker-result", result_file};
  };
  std::vector<VariantResult> results;
  for (const auto& v : variants) {
    o.variant = v;
    results.push_back(reproduce_variant(task, o));
  }
  if (!o.worker_seeds.empty()) return results;  // the process that started this worker reports
  const std::string md = results_markdown(task, results, with_finetune_epochs(o.budget, o.finetune_epochs));
  // results_<variant>_finetune-inverse_finetune-epochs-50.md: the results directory's own suffix.
  std::string setting = results_dir("", o.finetune, o.finetune_epochs, o.seed_set);
  std::replace(setting.begin(), setting.end(), '/', '_');
  const std::string path =
      o.work_dir + "/results_" + (variants.size() == 1 ? variants.front() : args.str(kind)) + setting + ".md";
  write_text_atomically(path, md);
  std::printf("%s\nwritten to %s (per-%s details: result.json and <method>/seed<k>/eval*.json|csv, rollouts*.png in "
              "%s/<%s>/)\n",
              md.c_str(), path.c_str(), kind.c_str(), o.work_dir.c_str(), kind.c_str());
  // A rerun that prints the same digests made the same numbers, to the bit (results.h).
  for (const auto& r : results)
    std::printf("numbers digest of %s/result.json: %s\n", r.directory.c_str(), numbers_digest(result_json(r)).c_str());
  return results;
}

namespace {

int reproduce_task(const Task& task, const Argv& argv) {
  reproduce(task, argv);
  return 0;
}

int report_task(const Task& task, const Argv& argv) {
  const std::string kind = task.variant_kind();
  std::vector<std::string> protocols;
  for (const auto& p : task.protocols()) protocols.push_back(p.name);
  Args args("fist report " + task.name() + " [--work-dir DIR] [--budget NAME] [--out-dir DIR]",
            "Builds the results page of `fist reproduce " + task.name() + "` from the result.json of every " + kind +
                " found under <work-dir>/<budget>/: results.md (every method beside the paper's numbers, the paper's "
                "claims checked) and results.png (the normalised score per " + kind + " and method).");
  args.option("work-dir", "runs/" + task.name(), "the --work-dir of fist reproduce " + task.name())
      .option("budget", "quick", "the budget whose results to report")
      .option("out-dir", "", "where results.md and results.png go (default <work-dir>/<budget>)")
      .option("starts", task.report_protocol(), "the protocol the chart and the paper's checks use: " + joined(protocols, " or "))
      .option(kind + "s", "", "comma-separated " + kind + "s to report (default: every " + kind + " with a result.json)")
      .option("finetune", "all", "which runs to report: those of --finetune all (the paper) or inverse")
      .option("finetune-epochs", "", "which runs to report: those of this --finetune-epochs (default: the budget's)")
      .option("seed-set", "dev", "which runs to report: those of this --seed-set", "dev|heldout")
      .flag("mixed-versions", "put results of different code versions on one page (each named there); without it "
                              "they are refused");
  if (!args.parse(argv)) return 0;
  const Budget budget_named = task.budget(args.str("budget"));
  const int finetune_epochs = finetune_epochs_option(args, budget_named);
  const Budget budget = with_finetune_epochs(budget_named, finetune_epochs);
  const std::string dir = args.str("work-dir") + "/" + budget.name;
  const std::string finetune = check_finetune(args.str("finetune"));
  const std::string seed_set = seed_set_option(args);
  const std::string out =
      args.str("out-dir").empty() ? results_dir(dir, finetune, finetune_epochs, seed_set) : args.str("out-dir");
  std::vector<std::string> chosen;
  for (const auto& name : split_list(args.str(kind + "s"))) chosen.push_back(task.variant_named(name));
  const auto results = read_results(task, dir, chosen, finetune, finetune_epochs, seed_set);
  check_code_versions(results, args.is_set("mixed-versions"), dir);
  std::filesystem::create_directories(out);
  render_report_png(task, results, args.str("starts"), out + "/results.png");
  // The page names the data the results were made on, as `fist reproduce` recorded it.
  const std::string md = report_markdown(task, results, with_data_options(budget, common_data_options(results)),
                                         "results.png", args.str("starts"));
  std::string page = md;
  if (seed_set == "heldout") {
    // The development seeds' runs of the same variants, where there are any, beside them.
    std::vector<std::string> found;
    for (const auto& r : results) found.push_back(r.variant);
    std::vector<VariantResult> development;
    for (const auto& v : found)
      if (std::filesystem::exists(results_dir(dir + "/" + v, finetune, finetune_epochs, "dev") + "/result.json"))
        development.push_back(read_results(task, dir, {v}, finetune, finetune_epochs, "dev").front());
    std::vector<VariantResult> both = results;
    both.insert(both.end(), development.begin(), development.end());
    check_code_versions(both, args.is_set("mixed-versions"), dir);  // one page, one code
    page += heldout_beside_development_markdown(task, results, development, args.str("starts"));
  }
  write_text_atomically(out + "/results.md", page);
  std::printf("%s\nwritten to %s/results.md and %s/results.png\n", page.c_str(), out.c_str(), out.c_str());
  return 0;
}

std::vector<Subcommand> per_task(const std::string& what, int (*command)(const Task&, const Argv&)) {
  std::vector<Subcommand> commands;
  for (const Task* t : tasks())
    commands.push_back({t->name(), what + " " + t->title() + " (" + t->paper_table() + ")",
                        [t, command](const Argv& argv) { return command(*t, argv); }});
  return commands;
}

}  // namespace

int report_command(const Argv& argv) { return dispatch("fist report", per_task("the results page of", report_task), argv); }

int methods_command(const Argv& argv) {
  Args args("fist methods [--markdown]",
            "Lists every task's methods with their origin (the paper's, the authors' code, beyond the paper) and "
            "what each is; --markdown prints docs/methods.md.");
  args.flag("markdown", "print the page as markdown (docs/methods.md is this output)");
  if (!args.parse(argv)) return 0;
  if (args.is_set("markdown")) {
    std::fputs(methods_markdown(tasks()).c_str(), stdout);
    return 0;
  }
  for (const Task* task : tasks()) {
    std::printf("%s (fist reproduce %s):\n", task->title().c_str(), task->name().c_str());
    for (const auto origin : {MethodOrigin::Paper, MethodOrigin::Authors, MethodOrigin::BeyondThePaper})
      for (const Method& m : task_method_list(*task))
        if (m.origin == origin)
          std::printf("  %-24s %-18s %s\n", m.name.c_str(), origin_label(origin), m.description.c_str());
  }
  return 0;
}

int reproduce_command(const Argv& argv) {
  return dispatch("fist reproduce", per_task("the paper's experiment on", reproduce_task), argv);
}

}  // namespace fist::cli
