#include "fist/tasks/antmaze/antmaze_task.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"
#include "fist/common/file_lock.h"
#include "fist/common/progress.h"
#include "fist/common/rng.h"
#include "fist/agents/target_fed_policy.h"
#include "fist/data/hdf5_io.h"
#include "fist/experiments/methods/methods.h"
#include "fist/experiments/stage_cache.h"
#include "fist/tasks/antmaze/ant_controller.h"
#include "fist/tasks/antmaze/ant_maze.h"
#include "fist/tasks/antmaze/antmaze_data.h"

namespace fist {

int64_t antmaze_data_episodes(const std::string& budget) {
  if (budget == "paper" || budget == "quick") return 1000;
  if (budget == "smoke") return 4;
  throw Error("unknown budget '" + budget + "' (expected quick, paper or smoke)");
}

MazeGridFrame antmaze_grid_frame() {
  // Cell (i, j) is centred at world (4 j - 4, 4 i - 4): row = y / 4 + 1, column = x / 4 + 1.
  MazeGridFrame f;
  f.row_x = 0;
  f.row_y = 1.0 / AntMazeGrid::kScale;
  f.row0 = 1;
  f.col_x = 1.0 / AntMazeGrid::kScale;
  f.col_y = 0;
  f.col0 = 1;
  return f;
}

std::vector<std::vector<double>> antmaze_random_starts(const MazeLayout& layout, MazeCell target, int count,
                                                       uint64_t seed) {
  AntMaze env(layout);
  std::vector<std::vector<double>> starts;
  for (uint64_t k = 0; static_cast<int>(starts.size()) < count; ++k) {
    Rng rng(derive_seed(seed, 7000 + k));
    env.reset_in_random_cell(rng);
    const auto p = env.position();
    if (AntMazeGrid::cell_of(p[0], p[1]) == target) continue;
    starts.push_back(env.observation());
  }
  return starts;
}

namespace {

constexpr int kEpisodeSteps = 1000;  // the paper's cap

// Episode length (the cap where it fails), success within 0.5 of the target, and whether the ant
// fell at any point of the episode.
class AntMazeScorer final : public EpisodeScorer {
 public:
  explicit AntMazeScorer(std::array<double, 2> target) : target_(target) {}
  void begin(const Environment&, const double* obs) override {
    success_ = false;
    fell_ = obs[2] < AntMaze::kFallenHeight;
  }
  bool after_step(const Environment&, const double* obs, int) override {
    fell_ = fell_ || obs[2] < AntMaze::kFallenHeight;
    success_ = std::hypot(obs[0] - target_[0], obs[1] - target_[1]) <= AntMaze::kSuccessRadius;
    return success_;
  }
  void finish(int steps, int max_steps, double* metrics) const override {
    metrics[0] = success_ ? steps : max_steps;
    metrics[1] = success_ ? 1.0 : 0.0;
    metrics[2] = fell_ ? 1.0 : 0.0;
  }

 private:
  std::array<double, 2> target_;
  bool success_ = false, fell_ = false;
};

// The goal-reaching controller without action noise, walking every slot to the target: the
// scale of the tables (what the data's own controller takes from the same starts).
class AntControllerPolicy final : public BatchPolicy {
 public:
  AntControllerPolicy(const MazeLayout& layout, std::array<double, 2> target, int64_t max_batch)
      : navigator_(layout), target_(target), max_batch_(max_batch) {}
  int64_t max_batch() const override { return max_batch_; }
  int64_t observation_size() const override { return AntMaze::kQpos + AntMaze::kQvel; }
  int64_t action_size() const override { return AntMaze::kActions; }
  void reset(int64_t, uint64_t) override {}
  void act_batch(int64_t n, const double* obs, double* actions) override {
    for (int64_t b = 0; b < n; ++b)
      navigator_.act(obs + b * (AntMaze::kQpos + AntMaze::kQvel), target_, actions + b * AntMaze::kActions);
  }

 private:
  AntNavigator navigator_;
  std::array<double, 2> target_;
  int64_t max_batch_;
};

// FIST (oracle) on AntMaze: the target is where the noiseless controller takes the ant in H steps
// from the current state. The observation is the whole physical state (qpos, qvel), so a scratch
// copy of the maze is set to it and stepped. It measures the skills apart from the demo look-up:
// how well they walk when every target is one they can reach.
Method ant_oracle_method(const AntMazeTaskConfig& config) {
  return {"fist-oracle", MethodOrigin::BeyondThePaper,
          "FIST (oracle, beyond the paper, whose oracle is PointMaze's): the fine-tuned skills with the target where "
          "the noiseless controller is H steps ahead",
          [config](MethodContext& c, int64_t max_batch) {
            FistPolicyOptions o;
            o.max_batch = max_batch;
            o.distance = LookupDistance::Euclidean;  // the look-up is unused; no distance model needed
            auto skills = make_skill_policy(c.finetuned_skills().model_path, "", c.demos(), o);
            const auto goal = AntMazeGrid::centre(find_maze_task_region(config.name, config.regions, c.variant()).target);
            auto scratch = std::make_shared<AntMaze>(std::make_shared<const AntMazeModel>(config.maze));
            auto navigator = std::make_shared<const AntNavigator>(config.maze);
            const int horizon = static_cast<int>(o.horizon);
            return std::unique_ptr<BatchPolicy>(std::make_unique<TargetFedPolicy>(
                std::move(skills), [scratch, navigator, goal, horizon](const double* observation, double* out) {
                  double action[AntMaze::kActions];
                  scratch->reset_to(observation);
                  for (int h = 0; h < horizon; ++h) {
                    scratch->observation(out);
                    navigator->act(out, goal, action);
                    scratch->step(action);
                  }
                  scratch->observation(out);
                }));
          },
          {skill_pretraining_stage()}};
}

std::vector<std::vector<double>> demo_starts(const Dataset& demos) {
  std::vector<std::vector<double>> starts;
  for (const auto& e : split_episodes(demos)) {
    const double* o = demos.observations.row(e.begin);
    starts.emplace_back(o, o + demos.observation_dim());
  }
  return starts;
}

class AntMazeTask final : public Task {
 public:
  explicit AntMazeTask(AntMazeTaskConfig config) : config_(std::move(config)) {
    check_maze_task_regions("AntMaze task '" + config_.name + "'", config_.maze, config_.regions);
  }
  std::string name() const override { return config_.name; }
  std::string title() const override { return "AntMaze"; }
  std::string paper_table() const override { return "Table 4 (FIST, SPiRL, BC+FT)"; }
  std::string variant_kind() const override { return "region"; }
  std::vector<std::string> variants() const override {
    std::vector<std::string> names;
    for (const auto& r : config_.regions) names.push_back(r.name);
    return names;
  }

  Budget budget(const std::string& name) const override {
    Budget b;
    b.name = name;
    b.max_steps = kEpisodeSteps;
    const int64_t episodes = antmaze_data_episodes(name);
    b.transitions = episodes * AntMazeEpisodeConfig().rows;
    b.data = std::to_string(episodes) + " episode" + (episodes == 1 ? "" : "s") +
             " of 1,001 steps from random starts to random goals on the maze with the region walled off";
    if (name == "paper") {
      b.skill_steps = 10000;
      b.distance_steps = 10000;
      b.distance_finetune_steps = 2000;
    } else if (name == "quick") {
      b.skill_steps = 2500;
      b.distance_steps = 5000;
      b.distance_finetune_steps = 1000;
      b.eval_starts = 20;
      b.eval_runs = 3;
    } else {  // smoke: the pipeline end to end in seconds; results mean nothing
      b.skill_steps = 20;
      b.distance_steps = 20;
      b.distance_finetune_steps = 5;
      b.finetune_epochs = 1;
      b.eval_starts = 2;
      b.eval_runs = 2;
      b.max_steps = 100;
    }
    return b;
  }
  std::vector<std::string> budget_names() const override { return {"quick", "paper", "smoke"}; }

  SkillTrainingConfig skill_pretraining(const Budget& budget) const override {
    SkillTrainingConfig c;
    c.model = SkillModelConfig::maze(AntMaze::kQpos + AntMaze::kQvel, AntMaze::kActions);
    // The authors' AntMaze latent size; their batch of 128 is left at the maze's 1024 (the same
    // windows in an eighth of the steps on a CPU).
    c.model.latent_dim = 32;
    // The authors' KL weight 1e-2 collapses the posterior on this data (KL 0.0006 per dimension
    // after 2,500 steps: the walking direction is already in the velocities, so z carried
    // nothing and FIST could not turn); 1e-3 keeps about 0.9 per dimension (docs/design.md, AntMaze).
    c.model.beta = 1e-3;
    c.model.with_state_prior = true;  // SPiRL's prior beside FIST's inverse model, as PointMaze's
    // Positions up to 36 m: without a clip the priors' NLLs blow up in RAdam's first plain steps.
    c.grad_clip_norm = 10;
    c.steps = budget.skill_steps;
    return c;
  }
  DistanceTrainingConfig distance_pretraining(const Budget& budget) const override {
    DistanceTrainingConfig c;
    c.model = DistanceModelConfig::for_state_dim(AntMaze::kQpos + AntMaze::kQvel);
    c.steps = budget.distance_steps;
    return c;
  }

  std::string data_settings(const std::string& variant, const Budget& budget, uint64_t seed) const override {
    return dataset_settings(variant, budget, seed);
  }
  // Generated shard by shard under `shared_dir` (a killed run keeps its finished shards), in a
  // folder named by the settings.
  Dataset generate_data(const std::string& variant, const Budget& budget, uint64_t seed, Progress* progress,
                        const std::string& shared_dir) const override {
    const std::string dir = keyed_dir(shared_dir + "/antmaze_data", dataset_settings(variant, budget, seed));
    {
      // Other processes on this work directory (other variants' runs, --jobs workers) and other
      // threads of this one make the shared data once: each FileLock opens the file anew, so
      // threads wait on each other as processes do.
      const bool show = !progress || progress->enabled();
      const FileLock file_lock(dir + ".lock", show ? "waiting for another process making the AntMaze data in " + dir : "");
      if (!std::filesystem::exists(dir + "/summary.json")) {
        AntMazeDataConfig c = dataset_config(budget, seed);
        c.progress = !progress || progress->enabled();
        generate_antmaze_dataset(find(variant).data_layout, dir, c);
      }
    }
    Dataset data = read_dataset(dir + "/antmaze_data.h5");
    if (progress) progress->update(data.size());
    return data;
  }
  std::string demo_settings(const std::string& variant, uint64_t seed) const override {
    const AntMazeRegion& r = find(variant);
    const AntMazeDemoConfig c = demo_config(seed);
    return nlohmann::json{{"generator", "antmaze-demos"},
                          {"version", kAntMazeDemoGeneratorVersion},
                          {"layout", config_.maze.to_string()},
                          {"start_layout", r.data_layout.to_string()},
                          {"target", {r.target.row, r.target.col}},
                          {"count", c.count},
                          {"seed", c.seed},
                          {"action_noise", c.action_noise},
                          {"min_length", c.min_length},
                          {"max_steps", c.max_steps},
                          {"max_attempts", c.max_attempts}}
        .dump();
  }
  Dataset generate_demos(const std::string& variant, uint64_t seed) const override {
    const AntMazeRegion& r = find(variant);
    return generate_antmaze_demos(config_.maze, r.data_layout, r.target, demo_config(seed));
  }
  void check_demos(const Dataset& demos, const std::string& source) const override {
    Task::check_demos(demos, source);
    if (demos.observation_dim() != AntMaze::kQpos + AntMaze::kQvel || demos.action_dim() != AntMaze::kActions)
      throw Error(source + ": AntMaze demos need 29 observation columns (qpos, qvel) and 8 action columns, got " +
                  std::to_string(demos.observation_dim()) + " and " + std::to_string(demos.action_dim()));
  }

  std::vector<EvaluationProtocol> protocols() const override {
    return {{"random", "random starts",
             "'random starts' are uniform free cells (outside the target's cell) with D4RL's reset noise, drawn "
             "from the seed."},
            {"replay", "demos' starts (replay)",
             "'demos' starts (replay)' are the demonstrations' own first states: following a memorised demo from "
             "where it began, a far easier test that is not the paper's protocol.",
             false}};
  }
  EvaluationScene scene(const std::string& variant, const std::map<std::string, std::string>& options) const override;
  std::vector<MetricSpec> metrics() const override {
    MetricSpec length{"length", "length", false, MetricSpread::StandardError, 1, kEpisodeSteps, 0};
    MetricSpec success{"success", "success", true, MetricSpread::Deviation, 2, 0, 1};
    MetricSpec fell{"fell", "fell", false, MetricSpread::Deviation, 2, 1, 0};
    return {length, success, fell};
  }
  std::string chart_metric() const override { return "length"; }
  std::string success_metric() const override { return "success"; }

  std::vector<PaperNumber> paper_numbers() const override {
    if (!config_.paper_numbers) return {};
    const char* table4 = "Table 4";
    const char* names[3] = {"left", "right", "bottom"};
    const double fist[3][4] = {{764.36, 8.93, 0.32, 0.04}, {903.98, 12.01, 0.22, 0.12}, {923.22, 6.36, 0.21, 0.07}};
    const double spirl[3][4] = {{1000, 0, 0.0, 0.0}, {1000, 0, 0.0, 0.0}, {957.85, 8.62, 0.12, 0.07}};
    std::vector<PaperNumber> n;
    for (int r = 0; r < 3; ++r) {
      n.push_back({names[r], "fist", "length", fist[r][0], fist[r][1], table4});
      n.push_back({names[r], "fist", "success", fist[r][2], fist[r][3], table4});
      n.push_back({names[r], "spirl", "length", spirl[r][0], spirl[r][1], table4});
      n.push_back({names[r], "spirl", "success", spirl[r][2], spirl[r][3], table4});
      n.push_back({names[r], "bc", "length", 1000, 0, table4});
      n.push_back({names[r], "bc", "success", 0.0, 0.0, table4});
    }
    return n;
  }

  // The ant's position is the first two coordinates of its observation.
  std::vector<Method> task_methods() const override {
    return {ant_oracle_method(config_), fist_position_targets_method(2), fist_position_targets_method(2, true),
            fist_position_anywhere_method(2), fist_position_targets_method(2, true, true),
            fist_position_anywhere_method(2, true)};
  }

 private:
  const AntMazeRegion& find(const std::string& variant) const {
    return find_maze_task_region(config_.name, config_.regions, variant);
  }
  AntMazeDataConfig dataset_config(const Budget& budget, uint64_t seed) const {
    AntMazeDataConfig c;
    c.episodes = antmaze_data_episodes(budget.name);
    c.seed = seed;
    c.workers = config_.data_workers > 0 ? config_.data_workers
                                         : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    return c;
  }
  // What changes the region's data set (the controller's settings are its defaults, under the version).
  std::string dataset_settings(const std::string& variant, const Budget& budget, uint64_t seed) const {
    const AntMazeDataConfig c = dataset_config(budget, seed);
    return nlohmann::json{{"generator", "antmaze-data"},
                          {"version", kAntMazeDataGeneratorVersion},
                          {"layout", find(variant).data_layout.to_string()},
                          {"episodes", c.episodes},
                          {"rows_per_episode", c.episode.rows},
                          {"action_noise", c.episode.action_noise},
                          {"seed", seed}}
        .dump();
  }
  AntMazeDemoConfig demo_config(uint64_t seed) const {
    AntMazeDemoConfig c;
    c.count = config_.demos;
    c.seed = seed;
    return c;
  }

  AntMazeTaskConfig config_;
};

EvaluationScene AntMazeTask::scene(const std::string& variant, const std::map<std::string, std::string>& options) const {
  if (!options.empty()) throw Error("AntMaze has no scene options (got '" + options.begin()->first + "')");
  const AntMazeRegion& region = find(variant);
  const MazeLayout maze = config_.maze;
  const MazeLayout data_layout = region.data_layout;
  const MazeCell target_cell = region.target;
  const std::array<double, 2> target = AntMazeGrid::centre(target_cell);
  EvaluationScene s;
  auto model = std::make_shared<const AntMazeModel>(maze);
  s.environment = [model] { return std::unique_ptr<Environment>(std::make_unique<AntMaze>(model)); };
  s.scorer = [target] { return std::unique_ptr<EpisodeScorer>(std::make_unique<AntMazeScorer>(target)); };
  // A step is 5 RK4 physics steps (about 0.5 ms): the batch's episodes step on every core.
  s.env_threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  s.starts = [maze, target_cell](const std::string& protocol, const Dataset& demos, int count, uint64_t seed) {
    if (protocol == "random") return antmaze_random_starts(maze, target_cell, count, seed);
    if (protocol == "replay") return demo_starts(demos);
    throw Error("unknown AntMaze protocol '" + protocol + "' (expected random or replay)");
  };
  s.reference_name = "goal-reaching controller";
  s.reference = [maze, target](int64_t max_batch) {
    return std::unique_ptr<BatchPolicy>(std::make_unique<AntControllerPolicy>(maze, target, max_batch));
  };
  s.render = [maze, data_layout, target](const Dataset& demos, const Rollouts& rollouts, const std::string& title,
                                         const std::string& path) {
    // Where each episode of run 0 first fell.
    const size_t S = static_cast<size_t>(rollouts.observation_size);
    PointMarkers falls{"where the ant fell", {}, {0.55, 0.1, 0.65, 1.0}, true};
    for (const auto& e : rollouts.episodes) {
      if (e.run != 0) continue;
      for (size_t k = 0; k + S <= e.observations.size(); k += S)
        if (e.observations[k + 2] < AntMaze::kFallenHeight) {
          falls.points.push_back({e.observations[k], e.observations[k + 1]});
          break;
        }
    }
    MazePlotOptions plot;
    plot.frame = antmaze_grid_frame();
    char full[256];
    std::snprintf(full, sizeof full, "%s (success %.2f, fell %.2f)", title.c_str(), rollouts.summary.metrics.at(1).mean,
                  rollouts.summary.metrics.at(2).mean);
    plot.title = full;
    plot.markers.push_back(falls);
    render_maze_rollouts_png(maze, data_layout, target, demos, rollouts, 1, plot, path);
  };
  return s;
}

}  // namespace

AntMazeTaskConfig paper_antmaze_config() {
  AntMazeTaskConfig c;
  c.maze = MazeLayout::builtin("large");
  c.regions = paper_maze_task_regions();
  c.paper_numbers = true;
  return c;
}

std::unique_ptr<Task> make_antmaze_task(AntMazeTaskConfig config) {
  return std::make_unique<AntMazeTask>(std::move(config));
}

}  // namespace fist
