#include "fist/experiments/reproduction.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fist/agents/build_policy.h"
#include "fist/common/atomic_file.h"
#include "fist/common/build_info.h"
#include "fist/common/error.h"
#include "fist/common/file_lock.h"
#include "fist/common/progress.h"
#include "fist/evaluation/policy_fit.h"
#include "fist/data/hdf5_io.h"
#include "fist/experiments/stage_cache.h"
#include "fist/training/checkpoint.h"
#include "fist/training/distance_trainer.h"
#include "fist/training/skill_trainer.h"

namespace fist {
namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

using TimedStage = std::function<bool(const std::string&, const std::function<bool()>&)>;

// The shared stages of one variant, trained on first use.
class VariantContext final : public MethodContext {
 public:
  // `data` and `demos` as read from `data_path` and `demos_path`.
  VariantContext(const Task& task, const ReproductionOptions& o, const std::string& dir, const Dataset& data,
                 const Dataset& demos, std::string data_path, std::string demos_path, std::string data_key,
                 std::string demos_key, TimedStage timed_stage)
      : task_(task), o_(o), dir_(dir), data_(data), demos_(demos), data_path_(std::move(data_path)),
        demos_path_(std::move(demos_path)), data_key_(std::move(data_key)), demos_key_(std::move(demos_key)),
        timed_(std::move(timed_stage)) {
    skills_ = task.skill_pretraining(o.budget);
    skills_.seed = o.seed;
    skills_.threads = o.threads;
    skills_.progress = o.progress;
    distance_ = task.distance_pretraining(o.budget);
    distance_.seed = o.seed;
    distance_.threads = o.threads;
    distance_.progress = o.progress;
  }

  void set_seed(uint64_t seed) {
    if (seed != seed_) ft_.reset(), dft_.reset();
    seed_ = seed;
  }

  const Task& task() const override { return task_; }
  const std::string& variant() const override { return o_.variant; }
  const Budget& budget() const override { return o_.budget; }
  const Dataset& data() const override { return data_; }
  const Dataset& demos() const override { return demos_; }
  uint64_t base_seed() const override { return o_.seed; }
  uint64_t seed() const override { return seed_; }
  const std::string& data_key() const override { return data_key_; }
  const std::string& demos_key() const override { return demos_key_; }

  SkillTrainingConfig skill_pretraining_config() const override { return skills_; }
  SkillTrainingConfig skill_finetune_config() const override {
    SkillTrainingConfig tune = skills_;
    tune.batch_size = 128;
    tune.steps = 0;
    tune.epochs = o_.budget.finetune_epochs;
    tune.lr_schedule = o_.budget.finetune_lr_schedule;
    tune.finetune = o_.finetune;
    tune.seed = seed_;
    return tune;
  }
  DistanceTrainingConfig distance_finetune_config() const override {
    DistanceTrainingConfig tune = distance_;
    tune.steps = o_.budget.distance_finetune_steps;
    tune.seed = seed_;
    return tune;
  }

  // Pretraining stages are keyed by the data's settings too, fine-tuning by the demos' as well.
  const TrainingResult& pretrained_skills() override {
    if (!pre_)
      pre_ = stage("skill pretraining",
                   [&] { return train_skills(data_, skills_, stage_dir("skills", to_json(skills_), data_key_)); });
    return *pre_;
  }
  const TrainingResult& finetuned_skills() override {
    if (!ft_) {
      const std::string init = pretrained_skills().model_path;
      const SkillTrainingConfig tune = skill_finetune_config();
      ft_ = stage("skill fine-tuning", [&] {
        return train_skills(demos_, tune, finetune_stage_dir("skills_finetuned", to_json(tune), init), init);
      });
    }
    return *ft_;
  }
  const TrainingResult& pretrained_distance() override {
    if (!dpre_)
      dpre_ = stage("distance pretraining", [&] {
        return train_distance(data_, nullptr, distance_, stage_dir("distance", to_json(distance_), data_key_));
      });
    return *dpre_;
  }
  const TrainingResult& finetuned_distance() override {
    if (!dft_) {
      const std::string init = pretrained_distance().model_path;
      const DistanceTrainingConfig tune = distance_finetune_config();
      dft_ = stage("distance fine-tuning", [&] {
        return train_distance(data_, &demos_, tune,
                              finetune_stage_dir("distance_finetuned", to_json(tune), init), init);
      });
    }
    return *dft_;
  }

  std::unique_ptr<BatchPolicy> skill_policy(PolicySpec spec, int64_t max_batch) override {
    spec.demos = demos_path_;
    if (spec.plan) spec.plan->data = data_path_;
    PolicyInputs in;
    in.demos = &demos_;
    in.plan_data = &data_;
    in.max_batch = max_batch;
    in.seed = seed_;
    BuiltPolicy built = build_policy(spec, in);
    // Its files by absolute path, so that `fist evaluate --policy` finds them from any folder.
    const auto absolute = [](std::string& path) {
      if (!path.empty()) path = fs::absolute(path).lexically_normal().string();
    };
    PolicySpec& r = built.spec;
    for (std::string* path : {&r.skills, &r.distance_model, &r.demos}) absolute(*path);
    if (r.plan) absolute(r.plan->data), absolute(r.plan->skills);
    recorded_policy_ = r;
    return std::move(built.policy);
  }
  // The spec of the last skill policy built, taken (none for a method that builds another policy).
  std::optional<PolicySpec> take_recorded_policy() {
    std::optional<PolicySpec> spec;
    spec.swap(recorded_policy_);
    return spec;
  }

  TrainingResult stage(const std::string& name, const std::function<TrainingResult()>& train) override {
    TrainingResult r;
    timed_(name, [&] { return (r = train()).from_cache; });
    return r;
  }
  std::string stage_dir(const std::string& kind, const std::string& settings_json,
                        const std::string& parent = "") const override {
    // A parent inside this variant's directory (a stage's model) keys by its path relative to it:
    // stage directories are named by content, so a copied or moved work directory keeps its cache.
    const std::string prefix = dir_ + "/";
    const bool inside = parent.compare(0, prefix.size(), prefix) == 0;
    return keyed_dir(dir_ + "/" + kind, settings_json, inside ? parent.substr(prefix.size()) : parent);
  }

 private:
  const Task& task_;
  const ReproductionOptions& o_;
  std::string dir_;
  const Dataset& data_;
  const Dataset& demos_;
  std::string data_path_, demos_path_;
  std::string data_key_, demos_key_;
  TimedStage timed_;
  SkillTrainingConfig skills_;
  DistanceTrainingConfig distance_;
  uint64_t seed_ = 0;
  std::optional<TrainingResult> pre_, ft_, dpre_, dft_;
  std::optional<PolicySpec> recorded_policy_;
};

// A child process running `argv` (argv[0] a path) with its stdout and stderr in `log_path`; killed
// if this object is destroyed before wait(), and when this process dies.
class WorkerProcess {
 public:
  WorkerProcess(const std::vector<std::string>& argv, const std::string& log_path) {
    if (argv.empty()) throw Error("a worker process needs a command");
    std::vector<char*> args;  // built before fork: the child only calls what is safe after it
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log < 0) throw Error(log_path + ": cannot create a worker's log: " + std::strerror(errno));
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ < 0) {
      const int e = errno;
      ::close(log);
      throw Error(std::string("cannot start a worker process: ") + std::strerror(e));
    }
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);
      ::dup2(log, STDOUT_FILENO);
      ::dup2(log, STDERR_FILENO);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::close(log);
  }
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;
  ~WorkerProcess() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    while (::waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
    }
  }
  // The exit status; 128 + the signal when a signal ended it.
  int wait() {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0)
      if (errno != EINTR) throw Error(std::string("waiting for a worker process: ") + std::strerror(errno));
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  pid_t pid_ = -1;
};

// The last `chars` characters of a text file ("" when unreadable), for an error message.
std::string file_tail(const std::string& path, size_t chars) {
  try {
    const std::string text = read_text_file(path);
    return text.size() <= chars ? text : "..." + text.substr(text.size() - chars);
  } catch (const std::exception&) {
    return "";
  }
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
    const std::string previous_budget = previous.contains("budget_settings") ? previous["budget_settings"].dump() : "";
    // And by what the methods trained on: regenerated data (a new generator version) or other
    // demos make other results.
    const std::string previous_inputs = previous.contains("inputs") ? previous["inputs"].dump() : "";
    if (previous.value("budget", "") == result.budget && previous_budget == result.budget_settings &&
        previous_inputs == result.inputs &&
        previous.value("seed", uint64_t{0}) == result.seed && previous.value("finetune", "all") == result.finetune &&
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

std::string results_dir(const std::string& variant_dir, const std::string& finetune, int finetune_epochs) {
  return (finetune == "all" ? variant_dir : variant_dir + "/finetune-" + finetune) +
         (finetune_epochs > 0 ? "/finetune-epochs-" + std::to_string(finetune_epochs) : std::string());
}

Budget with_finetune_epochs(Budget budget, int finetune_epochs) {
  if (finetune_epochs > 0) budget.finetune_epochs = finetune_epochs;
  return budget;
}

std::string results_options(const std::string& finetune, int finetune_epochs) {
  return (finetune == "all" ? std::string() : " --finetune " + finetune) +
         (finetune_epochs > 0 ? " --finetune-epochs " + std::to_string(finetune_epochs) : std::string());
}

VariantResult reproduce_variant(const Task& task, const ReproductionOptions& options) {
  ReproductionOptions o = options;
  if (o.finetune_epochs < 0)
    throw Error("reproduce " + task.name() + ": fine-tuning epochs must be positive (0: the budget's), got " +
                std::to_string(o.finetune_epochs));
  o.budget = with_finetune_epochs(o.budget, o.finetune_epochs);
  const auto t_start = std::chrono::steady_clock::now();
  const std::string who = "reproduce " + task.name();
  if (o.methods.empty()) throw Error(who + ": no method to run");
  if (o.seeds < 1) throw Error(who + ": seeds must be at least 1, got " + std::to_string(o.seeds));
  if (o.jobs < 1) throw Error(who + ": jobs must be at least 1, got " + std::to_string(o.jobs));
  const bool is_worker = !o.worker_seeds.empty();
  if (is_worker && o.worker_result.empty()) throw Error(who + ": a worker's seeds need a worker result file");
  task.check_variant(o.variant);
  const std::vector<Method> methods = task_method_list(task);
  std::vector<std::string> order;
  for (const auto& m : methods) order.push_back(m.name);
  for (const auto& m : o.methods) find_method(methods, m);  // unknown names fail before any work
  const std::string dir = o.work_dir + "/" + o.variant;
  fs::create_directories(dir);
  // A user's demo file: its runs and results go to <variant>/demos-<hash of the file>, beside the
  // shared data and pretraining; fine-tuning is keyed by the demos as always.
  const std::string user_demos_hash = o.demos_file.empty() ? "" : file_fingerprint(o.demos_file);
  const std::string user_demos_tag = o.demos_file.empty() ? "" : "demos-" + user_demos_hash.substr(0, 8);
  const std::string out_dir =
      results_dir(user_demos_tag.empty() ? dir : dir + "/" + user_demos_tag, o.finetune, o.finetune_epochs);
  fs::create_directories(out_dir);
  VariantResult result;
  result.task = task.name();
  result.variant = o.variant;
  for (const auto& p : task.protocols()) result.protocols.push_back(p.name);
  const std::vector<MetricSpec> metrics = task.metrics();
  for (const auto& m : metrics) result.metrics.push_back(m.name);
  result.directory = out_dir;
  result.budget = o.budget.name;
  result.budget_settings = budget_settings_json(o.budget);
  result.finetune = o.finetune;
  result.seed = o.seed;
  result.code = build_info_json().dump();
  auto stage = [&](const std::string& name, const std::function<bool()>& run) {
    const auto t0 = std::chrono::steady_clock::now();
    if (o.progress) std::fprintf(stderr, "== %s: %s\n", o.variant.c_str(), name.c_str());
    const bool cached = run();
    result.stages.push_back({name, seconds_since(t0), cached});
    if (o.progress && cached) std::fprintf(stderr, "   (cached)\n");
    return cached;
  };

  // 1. The offline data and the demos, from the task's generators.
  const std::string data_path = dir + "/data.h5";
  const std::string demos_path = user_demos_tag.empty() ? dir + "/demos.h5" : dir + "/" + user_demos_tag + "/demos.h5";
  const std::string data_key = task.data_settings(o.variant, o.budget, o.seed);
  // A user's demo file is keyed by its path and its contents' hash, so an edited file is read anew.
  Dataset user_demos;
  std::string demos_key = task.demo_settings(o.variant, o.seed);
  if (!o.demos_file.empty()) {
    user_demos = read_dataset(o.demos_file);
    task.check_demos(user_demos, o.demos_file);
    check_sizes_fit("--demos " + o.demos_file, user_demos.observation_dim(), user_demos.action_dim(),
                    *task.scene(o.variant).environment(), task.title() + " " + o.variant);
    demos_key = nlohmann::json{{"file", o.demos_file}, {"content", user_demos_hash}}.dump();
  }
  const auto as_json = [](const std::string& key) {
    const auto j = nlohmann::json::parse(key, nullptr, false);
    return j.is_discarded() ? nlohmann::json(key) : j;
  };
  result.inputs = nlohmann::json{{"data", as_json(data_key)}, {"demos", as_json(demos_key)}}.dump();
  stage("offline data", [&] {
    return cached_file_stage(dir + "/data.stage.json", data_path, data_key, [&] {
      Progress p(task.name() + " data", o.budget.transitions, "transitions", o.progress);
      const Dataset d = task.generate_data(o.variant, o.budget, o.seed, &p, o.work_dir + "/shared");
      p.finish();
      write_d4rl(data_path, d);
    });
  });
  stage("demos", [&] {
    return cached_file_stage(demos_path.substr(0, demos_path.size() - 3) + ".stage.json", demos_path, demos_key, [&] {
      write_d4rl(demos_path, o.demos_file.empty() ? task.generate_demos(o.variant, o.seed) : user_demos);
    });
  });
  const Dataset data = read_dataset(data_path);
  const Dataset demos = read_dataset(demos_path);
  VariantContext context(task, o, dir, data, demos, data_path, demos_path, data_key, demos_key, stage);

  // 2. Every method and seed: train what it needs (shared stages once), evaluate under every
  //    protocol. A drawn protocol draws its starts from the evaluation seed, so every seed meets
  //    new starts and every method of a seed the same ones.
  const std::vector<EvaluationProtocol> protocols = task.protocols();
  const EvaluationScene scene = task.scene(o.variant);
  const std::string success_name = task.success_metric();
  const size_t success = success_name.empty() ? metrics.size() : metric_index(metrics, success_name);
  std::map<uint64_t, std::vector<std::vector<std::vector<double>>>> starts_of_seed;  // [seed][protocol]
  auto starts_for = [&](uint64_t seed) -> const std::vector<std::vector<std::vector<double>>>& {
    auto it = starts_of_seed.find(seed);
    if (it == starts_of_seed.end()) {
      std::vector<std::vector<std::vector<double>>> per_protocol;
      for (const auto& p : protocols) per_protocol.push_back(scene.starts(p.name, demos, o.budget.eval_starts, seed));
      it = starts_of_seed.emplace(seed, std::move(per_protocol)).first;
    }
    return it->second;
  };
  int64_t max_batch = 0;
  for (size_t p = 0; p < protocols.size(); ++p)
    max_batch = std::max<int64_t>(
        max_batch, static_cast<int64_t>(starts_for(o.seed)[p].size()) * protocol_runs(protocols[p], o.budget));
  auto evaluate = [&](BatchPolicy& policy, size_t p, uint64_t seed, Progress* progress) {
    RolloutConfig rc;
    rc.runs = protocol_runs(protocols[p], o.budget);
    rc.max_steps = o.budget.max_steps;
    rc.seed = seed;
    rc.env_threads = scene.env_threads;
    Rollouts r = run_rollouts(scene.environment, scene.scorer, metrics, policy, starts_for(seed)[p], rc, progress);
    if (success < metrics.size()) r.summary.solved_starts = solved_starts(r, metrics.size(), success);
    return r;
  };
  auto suffix_of = [&](size_t p) { return p == 0 ? std::string() : "_" + protocols[p].name; };
  // Per protocol, seed and start: the reference's and every method's per-start means, for the
  // per-start table.
  struct StartRows {
    std::vector<std::string> columns;
    std::map<std::pair<uint64_t, size_t>, std::vector<double>> values;  // (seed, start) -> columns
  };
  std::vector<StartRows> per_start(protocols.size());
  auto add_per_start_means = [&](size_t p, uint64_t seed, const std::string& who,
                                 const std::vector<std::vector<double>>& means) {
    StartRows& rows = per_start[p];
    if (seed == o.seed)
      for (const auto& m : metrics) rows.columns.push_back(who + ":" + m.name);
    for (size_t s = 0; s < means.size(); ++s) {
      auto& row = rows.values[{seed, s}];
      row.insert(row.end(), means[s].begin(), means[s].end());
    }
  };
  nlohmann::json worker_rows = nlohmann::json::array();  // a worker's per-start means, for its parent
  auto add_per_start = [&](size_t p, uint64_t seed, const std::string& who, const Rollouts& r) {
    const auto means = per_start_means(r, metrics.size());
    add_per_start_means(p, seed, who, means);
    if (is_worker) worker_rows.push_back({{"protocol", p}, {"method", who}, {"seed", seed}, {"means", means}});
  };
  std::vector<uint64_t> seeds;
  for (int k = 0; k < o.seeds; ++k) seeds.push_back(o.seed + static_cast<uint64_t>(k));
  for (const uint64_t s : o.worker_seeds)
    if (std::find(seeds.begin(), seeds.end(), s) == seeds.end())
      throw Error(who + ": worker seed " + std::to_string(s) + " is not one of the run's seeds (" + seed_list(seeds) + ")");

  // The seeds this process runs; with jobs, the others go to worker processes, started before the
  // reference policy's runs so that they train meanwhile.
  std::vector<uint64_t> own_seeds = is_worker ? o.worker_seeds : seeds;
  struct Worker {
    std::vector<uint64_t> seeds;
    std::string result_file, log;
    std::unique_ptr<WorkerProcess> process;
  };
  std::vector<Worker> workers;
  if (!is_worker && o.jobs > 1 && seeds.size() > 1) {
    if (!o.worker_command) throw Error(who + ": jobs > 1 needs a command that starts a worker process");
    const size_t jobs = std::min(static_cast<size_t>(o.jobs), seeds.size());
    workers.resize(jobs - 1);
    own_seeds.clear();
    for (size_t i = 0; i < seeds.size(); ++i) (i % jobs == 0 ? own_seeds : workers[i % jobs - 1].seeds).push_back(seeds[i]);
    for (size_t k = 0; k < workers.size(); ++k) {
      Worker& w = workers[k];
      w.result_file = out_dir + "/worker" + std::to_string(k + 1) + ".json";
      w.log = out_dir + "/worker" + std::to_string(k + 1) + ".log";
      fs::remove(w.result_file);
      w.process = std::make_unique<WorkerProcess>(o.worker_command(o.variant, w.seeds, w.result_file), w.log);
      if (o.progress)
        std::fprintf(stderr, "== %s: seed %s in worker process %zu (its progress: %s)\n", o.variant.c_str(),
                     seed_list(w.seeds).c_str(), k + 1, w.log.c_str());
    }
  }

  // The task's reference policy first, from every seed's starts, for scale: its summary pools the
  // episodes of all seeds.
  if (scene.reference && !is_worker) {
    const auto reference = scene.reference(max_batch);
    result.reference_name = scene.reference_name;
    for (size_t p = 0; p < protocols.size(); ++p) {
      Rollouts pooled;
      for (const uint64_t seed : seeds) {
        const Rollouts r = evaluate(*reference, p, seed, nullptr);
        const std::string out = out_dir + "/reference/seed" + std::to_string(seed);
        fs::create_directories(out);
        write_rollouts(r, metrics, out + "/eval" + suffix_of(p) + ".json", out + "/eval" + suffix_of(p) + ".csv");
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
      pooled.summary = summarize(pooled.episodes, protocol_runs(protocols[p], o.budget), metrics);
      pooled.summary.starts = static_cast<int>(pooled.starts.size());
      if (success < metrics.size()) pooled.summary.solved_starts = solved_starts(pooled, metrics.size(), success);
      result.reference.push_back(pooled.summary);
    }
  }
  // result.json: this run's methods so far, plus those of an earlier run of the same settings
  // (merged afresh each time, so a method this run redoes replaces its earlier entry).
  const std::string result_path = out_dir + "/result.json";
  auto write_result = [&] {
    // Another command on this work directory may merge its methods at the same time: one at a
    // time, so that neither writes over the other's.
    const FileLock lock(result_path + ".lock", "waiting for another process writing " + result_path);
    VariantResult merged = result;
    merge_earlier_methods(task, order, result_path, merged);
    merged.wall_seconds = seconds_since(t_start);
    write_text_atomically(result_path, result_json(merged));
    return merged;
  };
  // With several processes, the shared stages of this run's methods first, this process starting
  // at its position among them (the first process at the first stage, worker k at the k-th), so
  // that while one trains the skills another trains the distance instead of waiting on its lock.
  // Every stage trains as it would on first use: the results are the same in any order.
  if (is_worker || !workers.empty()) {
    std::vector<SharedStage> shared;
    for (const auto& name : o.methods)
      for (const SharedStage& s : find_method(methods, name).shared_stages)
        if (std::none_of(shared.begin(), shared.end(), [&](const SharedStage& t) { return t.name == s.name; }))
          shared.push_back(s);
    const size_t position = static_cast<size_t>(std::find(seeds.begin(), seeds.end(), own_seeds.front()) - seeds.begin());
    for (size_t i = 0; i < shared.size(); ++i) shared[(position + i) % shared.size()].train(context);
  }
  for (const auto& name : o.methods) {
    const Method& method = find_method(methods, name);
    MethodResult mr;
    mr.method = name;
    mr.description = method.description;
    mr.origin = origin_name(method.origin);
    mr.code_version = build_info().version;
    for (const uint64_t seed : own_seeds) {
      const auto t_seed = std::chrono::steady_clock::now();
      context.set_seed(seed);
      context.take_recorded_policy();
      auto policy = method.make(context, max_batch);
      const std::string out = out_dir + "/" + name + "/seed" + std::to_string(seed);
      fs::create_directories(out);
      // The skill policy's spec, for `fist evaluate --policy`; a method of another policy has none.
      if (const auto spec = context.take_recorded_policy()) write_text_atomically(out + "/policy.json", to_json(*spec));
      else if (fs::exists(out + "/policy.json")) fs::remove(out + "/policy.json");
      std::vector<EvaluationSummary> summaries;
      stage("evaluation: " + name + " seed " + std::to_string(seed), [&] {
        for (size_t p = 0; p < protocols.size(); ++p) {
          const std::string suffix = suffix_of(p);
          Progress progress("evaluate " + name + " (" + protocols[p].label + ")",
                            static_cast<int64_t>(starts_for(seed)[p].size()) * protocol_runs(protocols[p], o.budget),
                            "episodes",
                            o.progress);
          const Rollouts r = evaluate(*policy, p, seed, &progress);
          progress.finish();
          write_rollouts(r, metrics, out + "/eval" + suffix + ".json", out + "/eval" + suffix + ".csv");
          write_per_start_csv(r, metrics, out + "/starts" + suffix + ".csv");
          add_per_start(p, seed, name, r);
          scene.render(demos, r, name + " on " + task.title() + " " + o.variant + ", " + protocols[p].label,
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
    result.methods.push_back(mr);
    // result.json after every method, so a later method's failure loses none of the earlier ones
    // (with workers, once all seeds are in).
    if (!is_worker && workers.empty()) write_result();
  }

  // A worker hands its seeds' results and per-start means to the process that started it.
  if (is_worker) {
    nlohmann::json out = nlohmann::json::parse(result_json(result));
    out["per_start"] = worker_rows;
    write_text_atomically(o.worker_result, out.dump() + "\n");
    return result;
  }
  // The workers' seeds, merged in seed order as if this process had run them.
  for (size_t k = 0; k < workers.size(); ++k) {
    Worker& w = workers[k];
    const int status = w.process->wait();
    if (status != 0 || !fs::exists(w.result_file))
      throw Error(who + ": the worker process for seed " + seed_list(w.seeds) + " failed (exit status " +
                  std::to_string(status) + "); the end of its log, " + w.log + ":\n" + file_tail(w.log, 2000));
    nlohmann::json handed_over;
    try {
      handed_over = nlohmann::json::parse(read_text_file(w.result_file));
    } catch (const nlohmann::json::exception& e) {
      throw Error(w.result_file + ": a worker's results are unreadable: " + e.what());
    }
    const VariantResult part = read_result(task, order, handed_over, w.result_file);
    for (const MethodResult& theirs : part.methods) {
      auto mine = std::find_if(result.methods.begin(), result.methods.end(),
                               [&](const MethodResult& m) { return m.method == theirs.method; });
      if (mine == result.methods.end())
        throw Error(w.result_file + ": results of method '" + theirs.method + "', which this run did not ask for");
      std::vector<std::pair<uint64_t, std::vector<EvaluationSummary>>> by_seed;
      for (size_t i = 0; i < mine->seeds.size(); ++i) by_seed.emplace_back(mine->seeds[i], mine->per_seed[i]);
      for (size_t i = 0; i < theirs.seeds.size(); ++i) by_seed.emplace_back(theirs.seeds[i], theirs.per_seed[i]);
      std::sort(by_seed.begin(), by_seed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      mine->seeds.clear();
      mine->per_seed.clear();
      for (auto& [seed, summaries] : by_seed) mine->seeds.push_back(seed), mine->per_seed.push_back(std::move(summaries));
      mine->seconds += theirs.seconds;
      fill_across_seeds(*mine);
    }
    // Per start, the reference's columns came first, then each method's in the run's order, as here.
    try {
      const auto& rows = handed_over.at("per_start");
      for (const std::string& name : o.methods)
        for (const auto& row : rows)
          if (row.at("method").get<std::string>() == name)
            add_per_start_means(row.at("protocol").get<size_t>(), row.at("seed").get<uint64_t>(), name,
                                row.at("means").get<std::vector<std::vector<double>>>());
    } catch (const nlohmann::json::exception& e) {
      throw Error(w.result_file + ": a worker's per-start rows are unreadable: " + e.what());
    }
    result.stages.insert(result.stages.end(), part.stages.begin(), part.stages.end());
    fs::remove(w.result_file);
  }

  // 3. The per-start table of every protocol: one row per seed and start, this run's methods.
  for (size_t p = 0; p < protocols.size(); ++p) {
    std::ostringstream csv;
    csv << "seed,start";
    const size_t state_size = starts_for(o.seed)[p].empty() ? 0 : starts_for(o.seed)[p].front().size();
    for (size_t k = 0; k < state_size; ++k) csv << ",state" << k;
    for (const auto& c : per_start[p].columns) csv << ',' << c;
    csv << '\n';
    for (const auto& [key, values] : per_start[p].values) {
      csv << key.first << ',' << key.second;
      for (double v : starts_for(key.first)[p].at(key.second)) csv << ',' << v;
      for (double v : values) csv << ',' << v;
      csv << '\n';
    }
    write_text_atomically(out_dir + "/per_start" + suffix_of(p) + ".csv", csv.str());
  }

  // 4. result.json: this run's methods, plus those of an earlier run of the same settings.
  return write_result();
}

}  // namespace fist
