#include "fist/experiments/pointmaze_reproduction.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <cstdio>
#include <filesystem>
#include <functional>

#include <nlohmann/json.hpp>

#include "fist/agents/export_networks.h"
#include "fist/agents/oracle_policy.h"
#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/data/hdf5_io.h"
#include "fist/envs/maze_data.h"
#include "fist/evaluation/maze_plot.h"
#include "fist/training/distance_trainer.h"
#include "fist/training/skill_trainer.h"
#include "fist/training/training_config.h"

namespace fist {
namespace fs = std::filesystem;

PointMazeBudget pointmaze_budget(const std::string& name) {
  PointMazeBudget b;
  b.name = name;
  if (name == "quick") {
    b.skill_steps = 2500;
    b.distance_steps = 10000;
    b.distance_finetune_steps = 2000;
  } else if (name == "paper") {
    b.skill_steps = 10000;
    b.distance_steps = 10000;
    b.distance_finetune_steps = 2000;
  } else if (name == "smoke") {  // checks the pipeline end to end in seconds; results mean nothing
    b.transitions = 50000;
    b.skill_steps = 30;
    b.distance_steps = 30;
    b.distance_finetune_steps = 10;
    b.finetune_epochs = 1;
    b.eval_starts = 2;
    b.eval_runs = 2;
  } else {
    throw Error("unknown budget '" + name + "' (expected quick, paper or smoke)");
  }
  return b;
}

namespace {

// Runs `produce` unless `stamp` already records the same settings (and `output` exists); the stamp
// is written after the output, so a killed stage is simply redone.
bool cached_stage(const std::string& stamp, const std::string& output, const nlohmann::json& settings,
                  const std::function<void()>& produce) {
  if (fs::exists(stamp) && fs::exists(output)) {
    try {
      if (nlohmann::json::parse(read_text_file(stamp)) == settings) return true;
    } catch (const nlohmann::json::exception&) {
    }
  }
  produce();
  write_text_atomically(stamp, settings.dump(2) + "\n");
  return false;
}

// A stage's directory is named by a hash of its settings (and of what it starts from), so changed
// settings train anew beside the old run and a rerun with the same settings finds its cache.
// Settings that do not change the result (threads, progress lines) are left out of the hash.
std::string keyed_dir(const std::string& base, const std::string& settings_json, const std::string& parent = "") {
  nlohmann::json settings = nlohmann::json::parse(settings_json);
  settings.erase("threads");
  settings.erase("progress");
  uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (const char c : settings.dump() + "|" + parent) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return base + "-" + std::string(hex).substr(0, 8);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct PaperRow {
  double fist_length, fist_length_se, fist_success, fist_success_std;
};
PaperRow paper_row(const std::string& region) {
  if (region == "left") return {363.87, 18.73, 0.99, 0.03};
  if (region == "right") return {571.21, 38.82, 0.91, 0.07};
  return {359.82, 3.62, 1.0, 0.0};
}

// The paper's PointMaze numbers for a method (FACTS 4), as text; "-" where it reports none.
std::pair<std::string, std::string> paper_method_row(const std::string& region, const std::string& method) {
  const int r = region == "left" ? 0 : region == "right" ? 1 : 2;
  char length[64], success[64];
  if (method == "fist") {
    const PaperRow p = paper_row(region);
    std::snprintf(length, sizeof length, "%.2f +- %.2f", p.fist_length, p.fist_length_se);
    std::snprintf(success, sizeof success, "%.2f +- %.2f", p.fist_success, p.fist_success_std);
    return {length, success};
  }
  const double spirl[3][2] = {{1966.7, 0.02}, {2000, 0.0}, {2000, 0.0}};
  const double bc[3][2] = {{1089.76, 0.74}, {1918.99, 0.07}, {1127.47, 0.87}};
  const double oracle_length[3] = {236.00, 280.93, 269.89};
  const double* row = method == "spirl" || method == "spirl-prior-ft" ? spirl[r] : method == "bc" ? bc[r] : nullptr;
  if (row) {
    std::snprintf(length, sizeof length, "%.2f", row[0]);
    std::snprintf(success, sizeof success, "%.2f", row[1]);
    return {length, success};
  }
  if (method == "fist-oracle") {
    std::snprintf(length, sizeof length, "%.2f", oracle_length[r]);
    return {length, "-"};
  }
  if (method == "fist-noisy-data" && region == "bottom") return {"621.02 +- 69.87", "1.00 +- 0.00"};  // limitation table
  return {"-", "-"};
}

}  // namespace

namespace {

nlohmann::json summary_json(const EvaluationSummary& s) {
  return nlohmann::json{{"mean_length", s.mean_length}, {"length_stderr", s.length_stderr},
                        {"success_rate", s.success_rate}, {"success_std", s.success_std}, {"episodes", s.episodes}};
}

AcrossSeeds across_seeds(const std::vector<EvaluationSummary>& runs, double EvaluationSummary::*field) {
  AcrossSeeds a;
  if (runs.empty()) return a;
  for (const auto& r : runs) a.mean += r.*field;
  a.mean /= static_cast<double>(runs.size());
  for (const auto& r : runs) a.std += (r.*field - a.mean) * (r.*field - a.mean);
  a.std = std::sqrt(a.std / static_cast<double>(runs.size()));
  return a;
}

nlohmann::json spread_json(const AcrossSeeds& a) { return nlohmann::json{{"mean", a.mean}, {"std", a.std}}; }

nlohmann::json method_json(const MethodResult& m, const std::string& description) {
  nlohmann::json per_seed = nlohmann::json::array();
  for (size_t k = 0; k < m.seeds.size(); ++k)
    per_seed.push_back({{"seed", m.seeds[k]}, {"random_starts", summary_json(m.random_starts[k])},
                        {"demo_starts", summary_json(m.demo_starts[k])}});
  return {{"description", description},
          {"seconds", m.seconds},
          {"seeds", per_seed},
          {"across_seeds",
           {{"random_starts", {{"mean_length", spread_json(m.length_random)}, {"success_rate", spread_json(m.success_random)}}},
            {"demo_starts", {{"mean_length", spread_json(m.length_demo)}, {"success_rate", spread_json(m.success_demo)}}}}}};
}

EvaluationSummary summary_from(const nlohmann::json& j) {
  EvaluationSummary s;
  s.mean_length = j.at("mean_length").get<double>();
  s.length_stderr = j.at("length_stderr").get<double>();
  s.success_rate = j.at("success_rate").get<double>();
  s.success_std = j.at("success_std").get<double>();
  s.episodes = j.at("episodes").get<int>();
  return s;
}

AcrossSeeds spread_from(const nlohmann::json& j) { return {j.at("mean").get<double>(), j.at("std").get<double>()}; }

MethodResult method_from_json(const std::string& name, const nlohmann::json& m) {
  MethodResult mr;
  mr.method = name;
  for (const auto& s : m.at("seeds")) {
    mr.seeds.push_back(s.at("seed").get<uint64_t>());
    mr.random_starts.push_back(summary_from(s.at("random_starts")));
    mr.demo_starts.push_back(summary_from(s.at("demo_starts")));
  }
  if (mr.seeds.empty()) throw Error("method '" + name + "' has no seed");
  mr.seconds = m.value("seconds", 0.0);
  const auto& a = m.at("across_seeds");
  mr.length_random = spread_from(a.at("random_starts").at("mean_length"));
  mr.success_random = spread_from(a.at("random_starts").at("success_rate"));
  mr.length_demo = spread_from(a.at("demo_starts").at("mean_length"));
  mr.success_demo = spread_from(a.at("demo_starts").at("success_rate"));
  return mr;
}

// Registry order (JSON objects do not keep one), then any names this build does not know.
std::vector<std::string> ordered_method_names(const nlohmann::json& methods) {
  std::vector<std::string> names;
  for (const auto& m : pointmaze_methods())
    if (methods.contains(m.name)) names.push_back(m.name);
  for (const auto& [name, _] : methods.items())
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  return names;
}

// The shared stages of one region, trained on first use.
class RegionContext final : public PointMazeMethodContext {
 public:
  RegionContext(const PointMazeReproductionOptions& o, const std::string& dir, const Dataset& data,
                const Dataset& demos, const MazeLayout& maze, std::array<double, 2> target,
                std::function<bool(const std::string&, const std::function<bool()>&)> timed_stage)
      : o_(o), dir_(dir), data_(data), demos_(demos), maze_(maze), target_(target), timed_(std::move(timed_stage)) {
    skills_.model = SkillModelConfig::maze(4, 2);
    // SPiRL's prior p(z | s) trains beside FIST's inverse model: both priors fit the detached
    // posterior, so neither changes the VAE, and one pretraining serves FIST and SPiRL.
    skills_.model.with_state_prior = true;
    skills_.steps = o.budget.skill_steps;
    skills_.seed = o.seed;
    skills_.threads = o.threads;
    skills_.progress = o.progress;
    distance_.model = DistanceModelConfig::for_state_dim(4);
    distance_.steps = o.budget.distance_steps;
    distance_.seed = o.seed;
    distance_.threads = o.threads;
    distance_.progress = o.progress;
  }

  void set_seed(uint64_t seed) {
    if (seed != seed_) ft_.reset(), dft_.reset();
    seed_ = seed;
  }

  const Dataset& data() const override { return data_; }
  const Dataset& demos() const override { return demos_; }
  const MazeLayout& maze() const override { return maze_; }
  std::array<double, 2> target() const override { return target_; }
  const PointMazeReproductionOptions& options() const override { return o_; }
  uint64_t seed() const override { return seed_; }

  SkillTrainingConfig skill_pretraining_config() const override { return skills_; }
  SkillTrainingConfig skill_finetune_config() const override {
    SkillTrainingConfig tune = skills_;
    tune.batch_size = 128;
    tune.steps = 0;
    tune.epochs = o_.budget.finetune_epochs;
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

  const TrainingResult& pretrained_skills() override {
    if (!pre_)
      pre_ = stage("skill pretraining", [&] { return train_skills(data_, skills_, stage_dir("skills", to_json(skills_))); });
    return *pre_;
  }
  const TrainingResult& finetuned_skills() override {
    if (!ft_) {
      const std::string init = pretrained_skills().model_path;
      const SkillTrainingConfig tune = skill_finetune_config();
      ft_ = stage("skill fine-tuning",
                  [&] { return train_skills(demos_, tune, stage_dir("skills_finetuned", to_json(tune), init), init); });
    }
    return *ft_;
  }
  const TrainingResult& pretrained_distance() override {
    if (!dpre_)
      dpre_ = stage("distance pretraining",
                    [&] { return train_distance(data_, nullptr, distance_, stage_dir("distance", to_json(distance_))); });
    return *dpre_;
  }
  const TrainingResult& finetuned_distance() override {
    if (!dft_) {
      const std::string init = pretrained_distance().model_path;
      const DistanceTrainingConfig tune = distance_finetune_config();
      dft_ = stage("distance fine-tuning", [&] {
        return train_distance(data_, &demos_, tune, stage_dir("distance_finetuned", to_json(tune), init), init);
      });
    }
    return *dft_;
  }

  TrainingResult stage(const std::string& name, const std::function<TrainingResult()>& train) override {
    TrainingResult r;
    timed_(name, [&] { return (r = train()).from_cache; });
    return r;
  }
  std::string stage_dir(const std::string& kind, const std::string& settings_json,
                        const std::string& parent = "") const override {
    return keyed_dir(dir_ + "/" + kind, settings_json, parent);
  }

 private:
  const PointMazeReproductionOptions& o_;
  std::string dir_;
  const Dataset& data_;
  const Dataset& demos_;
  const MazeLayout& maze_;
  std::array<double, 2> target_;
  std::function<bool(const std::string&, const std::function<bool()>&)> timed_;
  SkillTrainingConfig skills_;
  DistanceTrainingConfig distance_;
  uint64_t seed_ = 0;
  std::optional<TrainingResult> pre_, ft_, dpre_, dft_;
};

}  // namespace

std::string pointmaze_results_dir(const std::string& region_dir, const std::string& finetune) {
  return finetune == "all" ? region_dir : region_dir + "/finetune-" + finetune;
}

PointMazeRegionResult read_pointmaze_result(const std::string& path) {
  try {
    const auto j = nlohmann::json::parse(read_text_file(path));
    if (!j.contains("methods"))
      throw Error("it has no per-method results (written by an older fist: rerun fist reproduce pointmaze)");
    PointMazeRegionResult r;
    r.region = j.at("region").get<std::string>();
    r.directory = fs::path(path).parent_path().string();
    r.budget = j.at("budget").get<std::string>();
    r.finetune = j.value("finetune", "all");
    r.seed = j.at("seed").get<uint64_t>();
    r.fist = summary_from(j.at("fist"));
    r.fist_demo_starts = summary_from(j.at("fist_demo_starts"));
    r.oracle = summary_from(j.at("oracle"));
    r.oracle_demo_starts = summary_from(j.at("oracle_demo_starts"));
    r.wall_seconds = j.at("wall_seconds").get<double>();
    const auto& methods = j.at("methods");
    for (const auto& name : ordered_method_names(methods)) r.methods.push_back(method_from_json(name, methods.at(name)));
    if (r.methods.empty()) throw Error("it lists no method");
    for (const auto& s : j.at("stages"))
      r.stages.push_back({s.at("stage").get<std::string>(), s.at("seconds").get<double>(), s.at("cached").get<bool>()});
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not a result.json of fist reproduce pointmaze: " + e.what());
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
}

PointMazeRegionResult reproduce_pointmaze_region(const PointMazeReproductionOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  if (o.methods.empty()) throw Error("reproduce pointmaze: no method to run");
  if (o.seeds < 1) throw Error("reproduce pointmaze: seeds must be at least 1, got " + std::to_string(o.seeds));
  for (const auto& m : o.methods) pointmaze_method(m);  // unknown names fail before any work
  const MazeRegion& region = maze_region(o.region);
  const MazeLayout blocked = MazeLayout::builtin(region.blocked_layout);
  const MazeLayout large = MazeLayout::builtin("large");
  const std::string dir = o.work_dir + "/" + o.region;
  fs::create_directories(dir);
  const std::string results_dir = pointmaze_results_dir(dir, o.finetune);
  fs::create_directories(results_dir);
  PointMazeRegionResult result;
  result.region = o.region;
  result.directory = results_dir;
  result.budget = o.budget.name;
  result.finetune = o.finetune;
  result.seed = o.seed;
  auto stage = [&](const std::string& name, const std::function<bool()>& run) {
    const auto t0 = std::chrono::steady_clock::now();
    if (o.progress) std::fprintf(stderr, "== %s: %s\n", o.region.c_str(), name.c_str());
    const bool cached = run();
    result.stages.push_back({name, seconds_since(t0), cached});
    if (o.progress && cached) std::fprintf(stderr, "   (cached)\n");
    return cached;
  };

  // 1. Offline data on the blocked layout, and the demos on the unblocked maze.
  const std::string data_path = dir + "/data.h5", demos_path = dir + "/demos.h5";
  stage("offline data", [&] {
    const nlohmann::json s = {{"layout", blocked.name()}, {"transitions", o.budget.transitions}, {"seed", o.seed}};
    return cached_stage(dir + "/data.stage.json", data_path, s, [&] {
      MazeDataConfig c;
      c.transitions = o.budget.transitions;
      c.seed = o.seed;
      Progress p("maze data", c.transitions, "transitions", o.progress);
      const Dataset d = generate_maze_data(blocked, c, &p);
      p.finish();
      write_d4rl(data_path, d);
    });
  });
  stage("demos", [&] {
    const nlohmann::json s = {{"region", o.region}, {"count", 10}, {"seed", o.seed}};
    return cached_stage(dir + "/demos.stage.json", demos_path, s, [&] {
      MazeDemoConfig c;
      c.seed = o.seed;
      write_d4rl(demos_path, generate_maze_demos(large, region.target, c));
    });
  });
  const Dataset data = read_dataset(data_path);
  const Dataset demos = read_dataset(demos_path);
  const std::array<double, 2> target{double(region.target.row), double(region.target.col)};
  RegionContext context(o, dir, data, demos, large, target, stage);

  // 2. Every method and seed: train what it needs (shared stages once), evaluate from the fixed
  //    random starts and from the demos' starts. The start states are the same for every seed.
  MazeEvaluationConfig ec;
  ec.starts = o.budget.eval_starts;
  ec.runs = o.budget.eval_runs;
  ec.seed = o.seed;
  ec.target = target;
  ec.given_starts = maze_start_states(large, ec);
  MazeEvaluationConfig dc = ec;
  dc.given_starts = demo_start_states(demos);
  const int64_t max_batch = std::max<int64_t>(static_cast<int64_t>(ec.given_starts.size()),
                                              static_cast<int64_t>(dc.given_starts.size())) * ec.runs;
  for (const auto& name : o.methods) {
    const PointMazeMethod& method = pointmaze_method(name);
    MethodResult mr;
    mr.method = name;
    const auto t_method = std::chrono::steady_clock::now();
    for (int k = 0; k < o.seeds; ++k) {
      const uint64_t seed = o.seed + static_cast<uint64_t>(k);
      context.set_seed(seed);
      auto policy = method.make(context, max_batch);
      const std::string out = results_dir + "/" + name + "/seed" + std::to_string(seed);
      fs::create_directories(out);
      MazeEvaluation random_eval, demo_eval;
      stage("evaluation: " + name + " seed " + std::to_string(seed), [&] {
        MazeEvaluationConfig rc = ec, dcs = dc;
        rc.seed = dcs.seed = seed;
        Progress p("evaluate " + name, static_cast<int64_t>(rc.given_starts.size()) * rc.runs, "episodes", o.progress);
        random_eval = evaluate_maze(large, *policy, rc, &p);
        p.finish();
        demo_eval = evaluate_maze(large, *policy, dcs);
        write_evaluation(random_eval, out + "/eval.json", out + "/eval.csv");
        write_evaluation(demo_eval, out + "/eval_demo_starts.json", out + "/eval_demo_starts.csv");
        char title[200];
        std::snprintf(title, sizeof title, "%s on PointMaze %s: demos and rollouts (success %.2f)", name.c_str(),
                      o.region.c_str(), random_eval.summary.success_rate);
        render_rollouts_png(large, &blocked, demos, random_eval, title, out + "/rollouts.png");
        std::snprintf(title, sizeof title, "%s on PointMaze %s from the demos' starts (success %.2f)", name.c_str(),
                      o.region.c_str(), demo_eval.summary.success_rate);
        render_rollouts_png(large, &blocked, demos, demo_eval, title, out + "/rollouts_demo_starts.png");
        return false;
      });
      mr.seeds.push_back(seed);
      mr.random_starts.push_back(random_eval.summary);
      mr.demo_starts.push_back(demo_eval.summary);
    }
    mr.seconds = seconds_since(t_method);
    mr.length_random = across_seeds(mr.random_starts, &EvaluationSummary::mean_length);
    mr.success_random = across_seeds(mr.random_starts, &EvaluationSummary::success_rate);
    mr.length_demo = across_seeds(mr.demo_starts, &EvaluationSummary::mean_length);
    mr.success_demo = across_seeds(mr.demo_starts, &EvaluationSummary::success_rate);
    result.methods.push_back(mr);
  }
  // 3. The waypoint oracle from the same starts, for scale.
  OraclePolicy oracle(large, target, max_batch);
  const auto oracle_eval = evaluate_maze(large, oracle, ec);
  write_evaluation(oracle_eval, results_dir + "/eval_oracle.json", results_dir + "/eval_oracle.csv");
  result.oracle = oracle_eval.summary;
  result.oracle_demo_starts = evaluate_maze(large, oracle, dc).summary;

  // 4. result.json: this run's methods, plus those of an earlier run of the same setting that this
  //    run did not redo.
  nlohmann::json methods = nlohmann::json::object();
  for (const auto& m : result.methods) methods[m.method] = method_json(m, pointmaze_method(m.method).description);
  const std::string result_path = results_dir + "/result.json";
  if (fs::exists(result_path)) {
    std::string why;  // why the earlier file's methods are not kept
    try {
      const auto previous = nlohmann::json::parse(read_text_file(result_path));
      if (previous.value("budget", "") == o.budget.name && previous.value("seed", uint64_t{0}) == o.seed &&
          previous.value("finetune", "all") == o.finetune && previous.contains("methods")) {
        for (const auto& [name, entry] : previous.at("methods").items())
          if (!methods.contains(name)) methods[name] = entry;
      } else {
        why = "written by a run of other settings (budget, seed or fine-tuning)";
      }
    } catch (const nlohmann::json::exception& e) {
      why = std::string("unreadable (") + e.what() + ")";
    }
    if (!why.empty()) {  // set aside, not lost
      const std::string aside = results_dir + "/result.replaced.json";
      fs::rename(result_path, aside);
      std::fprintf(stderr, "%s: %s; moved to %s\n", result_path.c_str(), why.c_str(), aside.c_str());
    }
  }
  result.methods.clear();
  for (const auto& name : ordered_method_names(methods)) result.methods.push_back(method_from_json(name, methods.at(name)));
  result.fist = result.methods.front().random_starts.front();
  result.fist_demo_starts = result.methods.front().demo_starts.front();
  result.wall_seconds = seconds_since(t_start);

  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : result.stages) stages.push_back({{"stage", s.stage}, {"seconds", s.seconds}, {"cached", s.cached}});
  const nlohmann::json j = {{"region", o.region},
                            {"budget", o.budget.name},
                            {"seed", o.seed},
                            {"seeds", o.seeds},
                            {"finetune", o.finetune},
                            {"fist", summary_json(result.fist)},
                            {"fist_demo_starts", summary_json(result.fist_demo_starts)},
                            {"oracle", summary_json(result.oracle)},
                            {"oracle_demo_starts", summary_json(result.oracle_demo_starts)},
                            {"methods", methods},
                            {"stages", stages},
                            {"wall_seconds", result.wall_seconds}};
  write_text_atomically(result_path, j.dump(2) + "\n");
  return result;
}

std::string pointmaze_results_markdown(const std::vector<PointMazeRegionResult>& results, const PointMazeBudget& budget) {
  const std::string first_method = results.empty() ? "fist" : results.front().methods.front().method;
  std::string md = "| region | starts | " + first_method + " length (ours) | FIST length (paper) | " + first_method +
                   " success (ours) | FIST success (paper) | waypoint oracle length | wall time of the last run |\n"
                   "|---|---|---|---|---|---|---|---|\n";
  char line[512];
  for (const auto& r : results) {
    const PaperRow p = paper_row(r.region);
    const struct {
      const char* starts;
      const EvaluationSummary& fist;
      const EvaluationSummary& oracle;
    } rows[] = {{"demos' starts", r.fist_demo_starts, r.oracle_demo_starts}, {"random", r.fist, r.oracle}};
    for (const auto& row : rows) {
      std::snprintf(line, sizeof line,
                    "| %s | %s | %.2f +- %.2f | %.2f +- %.2f | %.2f +- %.2f | %.2f +- %.2f | %.2f | %.0f s |\n",
                    r.region.c_str(), row.starts, row.fist.mean_length, row.fist.length_stderr, p.fist_length,
                    p.fist_length_se, row.fist.success_rate, row.fist.success_std, p.fist_success, p.fist_success_std,
                    row.oracle.mean_length, r.wall_seconds);
      md += line;
    }
  }
  md += "\nBudget `" + budget.name + "`: " + std::to_string(budget.transitions) + " offline transitions, " +
        std::to_string(budget.skill_steps) + " skill pretraining steps (batch 1024), " +
        std::to_string(budget.distance_steps) + " distance steps, fine-tuning " +
        std::to_string(static_cast<int>(budget.finetune_epochs)) + " epochs over the demos' windows (batch 128); " +
        std::to_string(budget.eval_starts) + " start states x " + std::to_string(budget.eval_runs) +
        " runs, cap 2000 steps. 'demos' starts' are the 10 demonstrations' first states (the authors' code reads "
        "its 10 fixed starts from a per-region file; starting where the demos started is our reading of it); "
        "'random' starts are uniform free cells drawn from the seed, a harder test. Length: mean over runs +- "
        "standard error; success: mean +- standard deviation across runs (first seed). The waypoint oracle is the "
        "data's controller without action noise, for scale. The wall time is that of the last `fist reproduce` "
        "run of the region, cached stages taking no time.\n";

  bool several = false;
  for (const auto& r : results) several = several || r.methods.size() > 1 || r.methods.front().seeds.size() > 1;
  if (!several) return md;
  md += "\n### Every method (mean +- std across seeds)\n\n| region | method | seeds | length, demos' starts | success, "
        "demos' starts | length, random starts | success, random starts | paper length | paper success | time |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : results) {
    for (const auto& m : r.methods) {
      const auto paper = paper_method_row(r.region, m.method);
      std::snprintf(line, sizeof line,
                    "| %s | %s | %zu | %.1f +- %.1f | %.2f +- %.2f | %.1f +- %.1f | %.2f +- %.2f | %s | %s | %s |\n",
                    r.region.c_str(), m.method.c_str(), m.seeds.size(), m.length_demo.mean, m.length_demo.std,
                    m.success_demo.mean, m.success_demo.std, m.length_random.mean, m.length_random.std,
                    m.success_random.mean, m.success_random.std, paper.first.c_str(), paper.second.c_str(),
                    m.seconds > 0 ? (std::to_string(std::lround(m.seconds)) + " s").c_str() : "-");
      md += line;
    }
  }
  md += "\nPaper: Table 4 (FIST, SPiRL, BC+FT) and the oracle ablation (FIST (oracle) length); '-' where the paper "
        "reports no PointMaze number for that method; the noisy-data number is the paper's limitation table "
        "(Bottom). Time: the wall time of the run that produced the method's numbers (its own training and "
        "evaluation for every seed, and any shared stage it was the first to need); '-' where the result file "
        "predates the field.\n";
  return md;
}

}  // namespace fist
