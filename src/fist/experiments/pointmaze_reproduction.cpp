#include "fist/experiments/pointmaze_reproduction.h"

#include <chrono>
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
    b.skill_steps = 30000;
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

}  // namespace

PointMazeRegionResult reproduce_pointmaze_region(const PointMazeReproductionOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  const MazeRegion& region = maze_region(o.region);
  const MazeLayout blocked = MazeLayout::builtin(region.blocked_layout);
  const MazeLayout large = MazeLayout::builtin("large");
  const std::string dir = o.work_dir + "/" + o.region;
  fs::create_directories(dir);
  PointMazeRegionResult result;
  result.region = o.region;
  result.directory = dir;
  auto stage = [&](const std::string& name, const std::function<bool()>& run) {
    const auto t0 = std::chrono::steady_clock::now();
    if (o.progress) std::fprintf(stderr, "== %s: %s\n", o.region.c_str(), name.c_str());
    const bool cached = run();
    result.stages.push_back({name, seconds_since(t0), cached});
    if (o.progress && cached) std::fprintf(stderr, "   (cached)\n");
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

  // 2. Pretraining on the offline data, then fine-tuning on the demos.
  SkillTrainingConfig skills;
  skills.model = SkillModelConfig::maze(4, 2);
  skills.steps = o.budget.skill_steps;
  skills.seed = o.seed;
  skills.threads = o.threads;
  skills.progress = o.progress;
  TrainingResult pre, ft, dpre, dft;
  stage("skill pretraining", [&] { return (pre = train_skills(data, skills, keyed_dir(dir + "/skills", to_json(skills)))).from_cache; });
  SkillTrainingConfig tune = skills;
  tune.batch_size = 128;
  tune.steps = 0;
  tune.epochs = o.budget.finetune_epochs;
  tune.finetune = o.finetune;
  stage("skill fine-tuning", [&] {
    return (ft = train_skills(demos, tune, keyed_dir(dir + "/skills_finetuned", to_json(tune), pre.model_path),
                        pre.model_path))
        .from_cache;
  });
  DistanceTrainingConfig distance;
  distance.model = DistanceModelConfig::for_state_dim(4);
  distance.steps = o.budget.distance_steps;
  distance.seed = o.seed;
  distance.threads = o.threads;
  distance.progress = o.progress;
  stage("distance pretraining", [&] { return (dpre = train_distance(data, nullptr, distance, keyed_dir(dir + "/distance", to_json(distance)))).from_cache; });
  DistanceTrainingConfig dtune = distance;
  dtune.steps = o.budget.distance_finetune_steps;
  stage("distance fine-tuning", [&] {
    return (dft = train_distance(data, &demos, dtune, keyed_dir(dir + "/distance_finetuned", to_json(dtune), dpre.model_path),
                           dpre.model_path))
        .from_cache;
  });

  // 3. Evaluation of FIST and, for scale, of the waypoint oracle.
  MazeEvaluationConfig ec;
  ec.starts = o.budget.eval_starts;
  ec.runs = o.budget.eval_runs;
  ec.seed = o.seed;
  ec.target = {double(region.target.row), double(region.target.col)};
  MazeEvaluation fist_eval, oracle_eval;
  stage("evaluation", [&] {
    auto model = load_skill_model(ft.model_path);
    auto dist = load_distance_model(dft.model_path);
    FistPolicyOptions po;
    po.max_batch = ec.starts * ec.runs;
    const auto demo_episodes = split_episodes(demos);
    FistPolicy policy(export_fist_networks(*model, dist.get()), demos, demo_episodes, po);
    Progress p("evaluate fist", ec.starts * ec.runs, "episodes", o.progress);
    fist_eval = evaluate_maze(large, policy, ec, &p);
    p.finish();
    write_evaluation(fist_eval, dir + "/eval_fist.json", dir + "/eval_fist.csv");
    OraclePolicy oracle(large, ec.target, ec.starts * ec.runs);
    oracle_eval = evaluate_maze(large, oracle, ec);
    write_evaluation(oracle_eval, dir + "/eval_oracle.json", dir + "/eval_oracle.csv");
    char title[160];
    std::snprintf(title, sizeof title, "FIST on PointMaze %s: demos and rollouts (success %.2f)", o.region.c_str(),
                  fist_eval.summary.success_rate);
    render_rollouts_png(large, &blocked, demos, fist_eval, title, dir + "/rollouts.png");
    // The same from the demos' own start states: the paper does not say where its fixed starts are.
    MazeEvaluationConfig dc = ec;
    dc.given_starts = demo_start_states(demos);
    const auto fist_demo = evaluate_maze(large, policy, dc);
    write_evaluation(fist_demo, dir + "/eval_fist_demo_starts.json", dir + "/eval_fist_demo_starts.csv");
    const auto oracle_demo = evaluate_maze(large, oracle, dc);
    result.fist_demo_starts = fist_demo.summary;
    result.oracle_demo_starts = oracle_demo.summary;
    return false;
  });
  result.fist = fist_eval.summary;
  result.oracle = oracle_eval.summary;
  result.wall_seconds = seconds_since(t_start);

  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : result.stages) stages.push_back({{"stage", s.stage}, {"seconds", s.seconds}, {"cached", s.cached}});
  auto summary_json = [](const EvaluationSummary& s) {
    return nlohmann::json{{"mean_length", s.mean_length}, {"length_stderr", s.length_stderr},
                          {"success_rate", s.success_rate}, {"success_std", s.success_std}, {"episodes", s.episodes}};
  };
  const nlohmann::json j = {{"region", o.region},         {"budget", o.budget.name},
                            {"seed", o.seed},             {"finetune", o.finetune},
                            {"fist", summary_json(result.fist)}, {"oracle", summary_json(result.oracle)},
                            {"fist_demo_starts", summary_json(result.fist_demo_starts)},
                            {"oracle_demo_starts", summary_json(result.oracle_demo_starts)},
                            {"pretraining", pre.final_metrics}, {"finetuning", ft.final_metrics},
                            {"stages", stages},           {"wall_seconds", result.wall_seconds}};
  write_text_atomically(dir + "/result.json", j.dump(2) + "\n");
  return result;
}

std::string pointmaze_results_markdown(const std::vector<PointMazeRegionResult>& results, const PointMazeBudget& budget) {
  std::string md = "| region | starts | FIST length (ours) | FIST length (paper) | FIST success (ours) | FIST success (paper) | "
                   "waypoint oracle length | wall time |\n|---|---|---|---|---|---|---|---|\n";
  char line[512];
  for (const auto& r : results) {
    const PaperRow p = paper_row(r.region);
    const struct {
      const char* starts;
      const EvaluationSummary& fist;
      const EvaluationSummary& oracle;
    } rows[] = {{"random", r.fist, r.oracle}, {"demos' starts", r.fist_demo_starts, r.oracle_demo_starts}};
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
        " runs, cap 2000 steps; 'random' starts are drawn from the seed (uniform free cells), 'demos' starts' "
        "are the 10 demonstrations' first states (the paper does not say which it used). Length: mean over runs +- standard error; success: mean +- standard deviation "
        "across runs. The waypoint oracle is the data's controller without action noise, for scale.\n";
  return md;
}

}  // namespace fist
