#include "fist/experiments/reproduction.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/build_info.h"
#include "fist/common/error.h"
#include "fist/common/file_lock.h"
#include "fist/common/fingerprint.h"
#include "fist/common/progress.h"
#include "fist/evaluation/policy_fit.h"
#include "fist/data/hdf5_io.h"
#include "fist/experiments/experiment_spec.h"
#include "fist/experiments/per_start_table.h"
#include "fist/experiments/seed_workers.h"
#include "fist/experiments/stage_cache.h"
#include "fist/experiments/variant_context.h"

namespace fist {
namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// This run's methods, plus those of an earlier result.json of the same settings that this run did
// not redo; a file of other settings is set aside as result.replaced.json, not lost.
void merge_earlier_methods(const Task& task, const std::vector<std::string>& order, const std::string& path,
                           VariantResult& result) {
  if (!fs::exists(path)) return;
  std::string why;
  try {
    const auto previous = nlohmann::json::parse(read_text_file(path));
    // The budget by its numbers as well as its name: a budget whose steps or epochs changed between
    // builds trains other models.
    // Data options as numbers: files before they were typed hold each value's text.
    std::string previous_budget;
    if (previous.contains("budget_settings")) {
      nlohmann::json settings = previous["budget_settings"];
      if (settings.contains("data_options")) settings["data_options"] = data_options_of_settings(settings.dump());
      previous_budget = settings.dump();
    }
    // And by what the methods trained on: regenerated data (a new generator version) or other
    // demos make other results.
    const std::string previous_inputs = previous.contains("inputs") ? previous["inputs"].dump() : "";
    if (previous.value("budget", "") == result.budget && previous_budget == result.budget_settings &&
        previous_inputs == result.inputs &&
        previous.value("seed", uint64_t{0}) == result.seed && previous.value("seed_set", "dev") == result.seed_set &&
        previous.value("finetune", "all") == result.finetune &&
        previous.value("task", "") == result.task) {
      const VariantResult earlier = read_result(task, order, path);
      for (const auto& m : earlier.methods)
        if (!result.find(m.method)) result.methods.push_back(m);
    } else {
      why = "written by a run of other settings (task, budget or its numbers, seed, fine-tuning, data or demos)";
    }
  } catch (const nlohmann::json::exception& e) {
    why = std::string("unreadable (") + e.what() + ")";
  } catch (const Error& e) {
    why = std::string("unreadable (") + e.what() + ")";
  }
  if (!why.empty()) {
    const std::string aside = fs::path(path).parent_path().string() + "/result.replaced.json";
    fs::rename(path, aside);
    std::fprintf(stderr, "%s: %s; moved to %s\n", path.c_str(), why.c_str(), aside.c_str());
  }
  std::vector<MethodResult> ordered;
  for (const auto& name : order)
    if (const MethodResult* m = result.find(name)) ordered.push_back(*m);
  for (const auto& m : result.methods)
    if (std::find(order.begin(), order.end(), m.method) == order.end()) ordered.push_back(m);
  result.methods = std::move(ordered);
}

}  // namespace

std::string seed_list(const std::vector<uint64_t>& seeds) {
  std::string s;
  for (const uint64_t seed : seeds) s += (s.empty() ? "" : ",") + std::to_string(seed);
  return s;
}

uint64_t first_seed_of(const std::string& seed_set, uint64_t seed) {
  if (seed_set == "dev") return seed;
  if (seed_set == "heldout") return seed + kHeldoutSeedOffset;
  throw Error("unknown seed set '" + seed_set + "' (expected dev or heldout)");
}

std::string results_dir(const std::string& variant_dir, const std::string& finetune, int finetune_epochs,
                        const std::string& seed_set) {
  first_seed_of(seed_set, 0);  // checked
  return (finetune == "all" ? variant_dir : variant_dir + "/finetune-" + finetune) +
         (finetune_epochs > 0 ? "/finetune-epochs-" + std::to_string(finetune_epochs) : std::string()) +
         (seed_set == "dev" ? std::string() : "/" + seed_set);
}

Budget with_finetune_epochs(Budget budget, int finetune_epochs) {
  if (finetune_epochs > 0) budget.finetune_epochs = finetune_epochs;
  return budget;
}

std::string results_options(const std::string& finetune, int finetune_epochs, const std::string& seed_set) {
  return (finetune == "all" ? std::string() : " --finetune " + finetune) +
         (finetune_epochs > 0 ? " --finetune-epochs " + std::to_string(finetune_epochs) : std::string()) +
         (seed_set == "dev" ? std::string() : " --seed-set " + seed_set);
}

namespace {

using StartStates = std::vector<std::vector<std::vector<double>>>;  // [protocol][start][state]

// One variant's reproduction: 1. the offline data and the demos; 2. every method and seed (the
// reference policy first, seeds in worker processes with --jobs); 3. the per-start tables; 4.
// result.json. Each step a member function, the run's state the members.
class VariantPipeline {
 public:
  VariantPipeline(const Task& task, const ReproductionOptions& options);
  // A run that fails leaves no workers and no experiment file of theirs behind.
  ~VariantPipeline();
  VariantPipeline(const VariantPipeline&) = delete;
  VariantPipeline& operator=(const VariantPipeline&) = delete;
  VariantResult run();

 private:
  bool stage(const std::string& name, const std::function<bool()>& run);
  void prepare_inputs();
  const StartStates& starts_for(uint64_t seed);
  Rollouts evaluate(BatchPolicy& policy, size_t p, uint64_t seed, Progress* progress);
  std::string suffix_of(size_t p) const { return p == 0 ? std::string() : "_" + protocols_[p].name; }
  void add_per_start(size_t p, uint64_t seed, const std::string& who, const Rollouts& r);
  void choose_seeds();
  void run_reference();
  VariantResult write_result();
  void train_shared_stages();
  MethodResult run_method(const std::string& name);
  VariantResult hand_over();
  void merge_workers();
  void write_per_start_tables();

  const Task& task_;
  ReproductionOptions o_;
  const std::chrono::steady_clock::time_point t_start_ = std::chrono::steady_clock::now();
  const std::string who_;
  const bool is_worker_;
  std::vector<Method> methods_;
  std::vector<std::string> order_;
  std::string dir_, out_dir_, result_path_;
  std::string user_demos_hash_, user_demos_tag_;
  VariantResult result_;
  std::vector<MetricSpec> metrics_;
  std::vector<std::string> metric_names_;
  std::vector<EvaluationProtocol> protocols_;
  std::string data_path_, demos_path_;
  Dataset data_, demos_;
  std::unique_ptr<VariantContext> context_;
  std::unique_ptr<EvaluationScene> scene_;
  size_t success_ = 0;  // the success metric's index (metrics_.size(): none)
  std::map<uint64_t, StartStates> starts_of_seed_;
  int64_t max_batch_ = 0;
  std::vector<PerStartTable> per_start_;
  nlohmann::json worker_rows_ = nlohmann::json::array();  // a worker's per-start means, for its parent
  uint64_t first_seed_ = 0;  // of the seed set
  std::vector<uint64_t> seeds_, own_seeds_;
  std::vector<SeedWorker> workers_;
  std::string experiment_file_;  // the workers' experiment
};

VariantPipeline::VariantPipeline(const Task& task, const ReproductionOptions& options)
    : task_(task), o_(options), who_("reproduce " + task.name()), is_worker_(!options.worker_seeds.empty()) {
  if (o_.finetune_epochs < 0)
    throw Error("reproduce " + task.name() + ": fine-tuning epochs must be positive (0: the budget's), got " +
                std::to_string(o_.finetune_epochs));
  o_.budget = with_finetune_epochs(o_.budget, o_.finetune_epochs);
  if (o_.methods.empty()) throw Error(who_ + ": no method to run");
  if (o_.seeds < 1) throw Error(who_ + ": seeds must be at least 1, got " + std::to_string(o_.seeds));
  if (o_.jobs < 1) throw Error(who_ + ": jobs must be at least 1, got " + std::to_string(o_.jobs));
  if (is_worker_ && o_.worker_result.empty()) throw Error(who_ + ": a worker's seeds need a worker result file");
  task.check_variant(o_.variant);
  methods_ = task_method_list(task);
  for (const auto& m : methods_) order_.push_back(m.name);
  for (const auto& m : o_.methods) find_method(methods_, m);  // unknown names fail before any work
  dir_ = o_.work_dir + "/" + o_.variant;
  fs::create_directories(dir_);
  // A user's demo file: its runs and results go to <variant>/demos-<hash of the file>, beside the
  // shared data and pretraining; fine-tuning is keyed by the demos as always.
  user_demos_hash_ = o_.demos_file.empty() ? "" : file_fingerprint(o_.demos_file);
  user_demos_tag_ = o_.demos_file.empty() ? "" : "demos-" + user_demos_hash_.substr(0, 8);
  first_seed_ = first_seed_of(o_.seed_set, o_.seed);
  out_dir_ = results_dir(user_demos_tag_.empty() ? dir_ : dir_ + "/" + user_demos_tag_, o_.finetune, o_.finetune_epochs,
                         o_.seed_set);
  fs::create_directories(out_dir_);
  result_path_ = out_dir_ + "/result.json";
  result_.task = task.name();
  result_.variant = o_.variant;
  protocols_ = task.protocols();
  for (const auto& p : protocols_) result_.protocols.push_back(p.name);
  metrics_ = task.metrics();
  for (const auto& m : metrics_) metric_names_.push_back(m.name);
  result_.metrics = metric_names_;
  result_.directory = out_dir_;
  result_.budget = o_.budget.name;
  result_.budget_settings = budget_settings_json(o_.budget);
  result_.finetune = o_.finetune;
  result_.seed = o_.seed;
  result_.seed_set = o_.seed_set;
  result_.code = build_info_json().dump();
  result_.experiment = experiment_json(task, o_);
  per_start_.resize(protocols_.size());
}

bool VariantPipeline::stage(const std::string& name, const std::function<bool()>& run) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o_.progress) std::fprintf(stderr, "== %s: %s\n", o_.variant.c_str(), name.c_str());
  const bool cached = run();
  result_.stages.push_back({name, seconds_since(t0), cached});
  if (o_.progress && cached) std::fprintf(stderr, "   (cached)\n");
  return cached;
}

// 1. The offline data and the demos, from the task's generators (or the user's demo file).
void VariantPipeline::prepare_inputs() {
  data_path_ = dir_ + "/data.h5";
  demos_path_ = user_demos_tag_.empty() ? dir_ + "/demos.h5" : dir_ + "/" + user_demos_tag_ + "/demos.h5";
  const std::string data_key = task_.data_settings(o_.variant, o_.budget, o_.seed);
  // A user's demo file is keyed by its path and its contents' hash, so an edited file is read anew.
  Dataset user_demos;
  std::string demos_key = task_.demo_settings(o_.variant, o_.seed);
  if (!o_.demos_file.empty()) {
    user_demos = read_dataset(o_.demos_file);
    task_.check_demos(user_demos, o_.demos_file);
    check_sizes_fit("--demos " + o_.demos_file, user_demos.observation_dim(), user_demos.action_dim(),
                    *task_.scene(o_.variant).environment(), task_.title() + " " + o_.variant);
    demos_key = nlohmann::json{{"file", o_.demos_file}, {"content", user_demos_hash_}}.dump();
  }
  const auto as_json = [](const std::string& key) {
    const auto j = nlohmann::json::parse(key, nullptr, false);
    return j.is_discarded() ? nlohmann::json(key) : j;
  };
  result_.inputs = nlohmann::json{{"data", as_json(data_key)}, {"demos", as_json(demos_key)}}.dump();
  stage("offline data", [&] {
    return cached_file_stage(dir_ + "/data.stage.json", data_path_, data_key, [&] {
      Progress p(task_.name() + " data", o_.budget.transitions, "transitions", o_.progress);
      const Dataset d = task_.generate_data(o_.variant, o_.budget, o_.seed, &p, o_.work_dir + "/shared");
      p.finish();
      write_d4rl(data_path_, d);
    }, o_.progress);
  });
  stage("demos", [&] {
    return cached_file_stage(demos_path_.substr(0, demos_path_.size() - 3) + ".stage.json", demos_path_, demos_key, [&] {
      write_d4rl(demos_path_, o_.demos_file.empty() ? task_.generate_demos(o_.variant, o_.seed) : user_demos);
    }, o_.progress);
  });
  data_ = read_dataset(data_path_);
  demos_ = read_dataset(demos_path_);
  context_ = std::make_unique<VariantContext>(
      task_, o_, dir_, data_, demos_, data_path_, demos_path_, data_key, demos_key,
      [this](const std::string& name, const std::function<bool()>& run) { return stage(name, run); });
}

// A drawn protocol draws its starts from the evaluation seed, so every seed meets new starts and
// every method of a seed the same ones.
const StartStates& VariantPipeline::starts_for(uint64_t seed) {
  auto it = starts_of_seed_.find(seed);
  if (it == starts_of_seed_.end()) {
    StartStates per_protocol;
    for (const auto& p : protocols_) per_protocol.push_back(scene_->starts(p.name, demos_, o_.budget.eval_starts, seed));
    it = starts_of_seed_.emplace(seed, std::move(per_protocol)).first;
  }
  return it->second;
}

Rollouts VariantPipeline::evaluate(BatchPolicy& policy, size_t p, uint64_t seed, Progress* progress) {
  RolloutConfig rc;
  rc.runs = protocol_runs(protocols_[p], o_.budget);
  rc.max_steps = o_.budget.max_steps;
  rc.seed = seed;
  rc.env_threads = scene_->env_threads;
  Rollouts r = run_rollouts(scene_->environment, scene_->scorer, metrics_, policy, starts_for(seed)[p], rc, progress);
  if (success_ < metrics_.size()) r.summary.solved_starts = solved_starts(r, metrics_.size(), success_);
  return r;
}

// Per protocol, seed and start: the reference's and every method's per-start means.
void VariantPipeline::add_per_start(size_t p, uint64_t seed, const std::string& who, const Rollouts& r) {
  const auto means = per_start_means(r, metrics_.size());
  per_start_[p].add(seed, who, metric_names_, means, seed == first_seed_);
  if (is_worker_) worker_rows_.push_back({{"protocol", p}, {"method", who}, {"seed", seed}, {"means", means}});
}

// The seeds this process runs; with jobs, the others go to worker processes, started before the
// reference policy's runs so that they train meanwhile.
void VariantPipeline::choose_seeds() {
  for (int k = 0; k < o_.seeds; ++k) seeds_.push_back(first_seed_ + static_cast<uint64_t>(k));
  for (const uint64_t s : o_.worker_seeds)
    if (std::find(seeds_.begin(), seeds_.end(), s) == seeds_.end())
      throw Error(who_ + ": worker seed " + std::to_string(s) + " is not one of the run's seeds (" + seed_list(seeds_) +
                  ")");
  own_seeds_ = is_worker_ ? o_.worker_seeds : seeds_;
  if (!is_worker_ && o_.jobs > 1 && seeds_.size() > 1) {
    if (!o_.worker_command) throw Error(who_ + ": jobs > 1 needs a command that starts a worker process");
    // The workers' experiment is this one, as a file of this process's (removed when they are done).
    experiment_file_ = out_dir_ + "/experiment." + std::to_string(::getpid()) + ".json";
    write_text_atomically(experiment_file_, result_.experiment);
    own_seeds_ = start_seed_workers(o_, experiment_file_, seeds_, out_dir_, workers_);
  }
}

VariantPipeline::~VariantPipeline() {
  workers_.clear();  // stops any still running before their experiment file goes
  std::error_code ec;
  if (!experiment_file_.empty()) fs::remove(experiment_file_, ec);
}

// The task's reference policy first, from every seed's starts, for scale: its summary pools the
// episodes of all seeds.
void VariantPipeline::run_reference() {
  if (!scene_->reference || is_worker_) return;
  const auto reference = scene_->reference(max_batch_);
  result_.reference_name = scene_->reference_name;
  for (size_t p = 0; p < protocols_.size(); ++p) {
    Rollouts pooled;
    for (const uint64_t seed : seeds_) {
      const Rollouts r = evaluate(*reference, p, seed, nullptr);
      const std::string out = out_dir_ + "/reference/seed" + std::to_string(seed);
      fs::create_directories(out);
      write_rollouts(r, metrics_, out + "/eval" + suffix_of(p) + ".json", out + "/eval" + suffix_of(p) + ".csv");
      add_per_start(p, seed, "reference", r);
      const int offset = static_cast<int>(pooled.starts.size());
      for (EpisodeRecord e : r.episodes) {
        e.start += offset;
        e.observations.clear();
        pooled.episodes.push_back(std::move(e));
      }
      pooled.starts.insert(pooled.starts.end(), r.starts.begin(), r.starts.end());
      pooled.config = r.config;
    }
    pooled.summary = summarize(pooled.episodes, protocol_runs(protocols_[p], o_.budget), metrics_);
    pooled.summary.starts = static_cast<int>(pooled.starts.size());
    if (success_ < metrics_.size()) pooled.summary.solved_starts = solved_starts(pooled, metrics_.size(), success_);
    result_.reference.push_back(pooled.summary);
  }
}

// result.json: this run's methods so far, plus those of an earlier run of the same settings
// (merged afresh each time, so a method this run redoes replaces its earlier entry).
VariantResult VariantPipeline::write_result() {
  // Another command on this work directory may merge its methods at the same time: one at a
  // time, so that neither writes over the other's.
  const FileLock lock(result_path_ + ".lock", o_.progress ? "waiting for another process writing " + result_path_ : "");
  VariantResult merged = result_;
  merge_earlier_methods(task_, order_, result_path_, merged);
  merged.wall_seconds = seconds_since(t_start_);
  write_text_atomically(result_path_, result_json(merged));
  return merged;
}

// With several processes, the shared stages of this run's methods first, this process starting
// at its position among them (the first process at the first stage, worker k at the k-th), so
// that while one trains the skills another trains the distance instead of waiting on its lock.
// Every stage trains as it would on first use: the results are the same in any order.
void VariantPipeline::train_shared_stages() {
  if (!is_worker_ && workers_.empty()) return;
  std::vector<SharedStage> shared;
  for (const auto& name : o_.methods)
    for (const SharedStage& s : find_method(methods_, name).shared_stages)
      if (std::none_of(shared.begin(), shared.end(), [&](const SharedStage& t) { return t.name == s.name; }))
        shared.push_back(s);
  const size_t position = static_cast<size_t>(std::find(seeds_.begin(), seeds_.end(), own_seeds_.front()) - seeds_.begin());
  for (size_t i = 0; i < shared.size(); ++i) shared[(position + i) % shared.size()].train(*context_);
}

// One method on this process's seeds: train what it needs (shared stages once), evaluate under
// every protocol.
MethodResult VariantPipeline::run_method(const std::string& name) {
  const Method& method = find_method(methods_, name);
  MethodResult mr;
  mr.method = name;
  mr.description = method.description;
  mr.origin = origin_name(method.origin);
  mr.code_version = build_info().version;
  for (const uint64_t seed : own_seeds_) {
    const auto t_seed = std::chrono::steady_clock::now();
    context_->set_seed(seed);
    context_->take_recorded_policy();
    auto policy = method.make(*context_, max_batch_);
    const std::string out = out_dir_ + "/" + name + "/seed" + std::to_string(seed);
    fs::create_directories(out);
    // The skill policy's spec, for `fist evaluate --policy`; a method of another policy has none.
    if (const auto spec = context_->take_recorded_policy()) write_text_atomically(out + "/policy.json", to_json(*spec));
    else if (fs::exists(out + "/policy.json")) fs::remove(out + "/policy.json");
    std::vector<EvaluationSummary> summaries;
    stage("evaluation: " + name + " seed " + std::to_string(seed), [&] {
      for (size_t p = 0; p < protocols_.size(); ++p) {
        const std::string suffix = suffix_of(p);
        Progress progress("evaluate " + name + " (" + protocols_[p].label + ")",
                          static_cast<int64_t>(starts_for(seed)[p].size()) * protocol_runs(protocols_[p], o_.budget),
                          "episodes", o_.progress);
        const Rollouts r = evaluate(*policy, p, seed, &progress);
        progress.finish();
        write_rollouts(r, metrics_, out + "/eval" + suffix + ".json", out + "/eval" + suffix + ".csv");
        write_per_start_csv(r, metrics_, out + "/starts" + suffix + ".csv");
        add_per_start(p, seed, name, r);
        scene_->render(demos_, r, name + " on " + task_.title() + " " + o_.variant + ", " + protocols_[p].label,
                       out + "/rollouts" + suffix + ".png");
        summaries.push_back(r.summary);
      }
      return false;
    });
    mr.seeds.push_back(seed);
    mr.per_seed.push_back(summaries);
    mr.seconds += seconds_since(t_seed);
  }
  fill_across_seeds(mr);
  return mr;
}

// A worker hands its seeds' results and per-start means to the process that started it.
VariantResult VariantPipeline::hand_over() {
  nlohmann::json out = nlohmann::json::parse(result_json(result_));
  out["per_start"] = worker_rows_;
  write_text_atomically(o_.worker_result, out.dump() + "\n");
  return result_;
}

// The workers' seeds, merged in seed order as if this process had run them.
void VariantPipeline::merge_workers() {
  for (SeedWorker& w : workers_) {
    const nlohmann::json handed_over = wait_for_worker(w, who_);
    const VariantResult part = read_result(task_, order_, handed_over, w.result_file);
    merge_worker_methods(result_, part, w.result_file);
    // Per start, the reference's columns came first, then each method's in the run's order, as here.
    try {
      const auto& rows = handed_over.at("per_start");
      for (const std::string& name : o_.methods)
        for (const auto& row : rows)
          if (row.at("method").get<std::string>() == name)
            per_start_.at(row.at("protocol").get<size_t>())
                .add(row.at("seed").get<uint64_t>(), name, metric_names_,
                     row.at("means").get<std::vector<std::vector<double>>>(), row.at("seed").get<uint64_t>() == first_seed_);
    } catch (const nlohmann::json::exception& e) {
      throw Error(w.result_file + ": a worker's per-start rows are unreadable: " + e.what());
    }
    result_.stages.insert(result_.stages.end(), part.stages.begin(), part.stages.end());
    fs::remove(w.result_file);
  }
  if (!experiment_file_.empty()) fs::remove(experiment_file_);
}

// 3. The per-start table of every protocol: one row per seed and start, this run's methods.
void VariantPipeline::write_per_start_tables() {
  for (size_t p = 0; p < protocols_.size(); ++p) {
    const size_t state_size = starts_for(first_seed_)[p].empty() ? 0 : starts_for(first_seed_)[p].front().size();
    const std::string csv =
        per_start_[p].csv(state_size, [&](uint64_t seed) -> const std::vector<std::vector<double>>& { return starts_for(seed)[p]; });
    write_text_atomically(out_dir_ + "/per_start" + suffix_of(p) + ".csv", csv);
  }
}

VariantResult VariantPipeline::run() {
  prepare_inputs();
  // 2. Every method and seed.
  scene_ = std::make_unique<EvaluationScene>(task_.scene(o_.variant));
  const std::string success_name = task_.success_metric();
  success_ = success_name.empty() ? metrics_.size() : metric_index(metrics_, success_name);
  for (size_t p = 0; p < protocols_.size(); ++p)
    max_batch_ = std::max<int64_t>(
        max_batch_, static_cast<int64_t>(starts_for(first_seed_)[p].size()) * protocol_runs(protocols_[p], o_.budget));
  choose_seeds();
  run_reference();
  train_shared_stages();
  for (const auto& name : o_.methods) {
    result_.methods.push_back(run_method(name));
    // result.json after every method, so a later method's failure loses none of the earlier ones
    // (with workers, once all seeds are in).
    if (!is_worker_ && workers_.empty()) write_result();
  }
  if (is_worker_) return hand_over();
  merge_workers();
  write_per_start_tables();
  // 4. result.json: this run's methods, plus those of an earlier run of the same settings.
  return write_result();
}

}  // namespace

VariantResult reproduce_variant(const Task& task, const ReproductionOptions& options) {
  return VariantPipeline(task, options).run();
}

}  // namespace fist
