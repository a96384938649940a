#include "fist/tasks/pointmaze/pointmaze_task.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"
#include "fist/common/rng.h"
#include "fist/experiments/report.h"
#include "fist/experiments/results.h"
#include "fist/evaluation/maze_plot.h"
#include "fist/tasks/pointmaze/oracle_policy.h"
#include "fist/tasks/pointmaze/point_maze.h"

namespace fist {

MazeDataConfig pointmaze_data_config(const Budget& budget, uint64_t seed) {
  MazeDataConfig c;
  c.transitions = budget.transitions;
  c.seed = seed;
  return c;
}

namespace {

nlohmann::json controller_json(const WaypointControllerConfig& c) {
  return {{"p_gain", c.p_gain}, {"d_gain", c.d_gain}, {"solve_threshold", c.solve_threshold},
          {"waypoint_noise", c.waypoint_noise}, {"max_plan_cells", c.max_plan_cells}};
}

std::array<double, 2> target_of(const PointMazeRegion& region) { return {double(region.target.row), double(region.target.col)}; }

// Success within PointMaze::kSuccessRadius of the target; a failed episode counts the cap as its length.
class MazeScorer final : public EpisodeScorer {
 public:
  explicit MazeScorer(std::array<double, 2> target) : target_(target) {}
  void begin(const Environment&, const double*) override { success_ = false; }
  bool after_step(const Environment&, const double* obs, int) override {
    success_ = std::hypot(obs[0] - target_[0], obs[1] - target_[1]) <= PointMaze::kSuccessRadius;
    return success_;
  }
  void finish(int steps, int max_steps, double* metrics) const override {
    metrics[0] = success_ ? steps : max_steps;
    metrics[1] = success_ ? 1.0 : 0.0;
  }

 private:
  std::array<double, 2> target_;
  bool success_ = false;
};

class PointMazeTask final : public Task {
 public:
  explicit PointMazeTask(PointMazeTaskConfig config) : config_(std::move(config)) {
    check_maze_task_regions("PointMaze task '" + config_.name + "'", config_.maze, config_.regions);
  }
  std::string name() const override { return config_.name; }
  std::string title() const override { return "PointMaze"; }
  std::string paper_table() const override {
    return "Table 4 (FIST, SPiRL, BC+FT), the oracle ablation (FIST (oracle) length) and the limitation table "
           "(noisy data, Bottom)";
  }
  std::string variant_kind() const override { return "region"; }
  std::vector<std::string> variants() const override {
    std::vector<std::string> names;
    for (const auto& r : config_.regions) names.push_back(r.name);
    return names;
  }

  Budget budget(const std::string& name) const override {
    Budget b;
    b.name = name;
    b.transitions = 4'000'000;
    b.max_steps = 2000;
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
  std::vector<std::string> budget_names() const override { return {"quick", "paper", "smoke"}; }

  SkillTrainingConfig skill_pretraining(const Budget& budget) const override {
    SkillTrainingConfig c;
    c.model = SkillModelConfig::maze(4, 2);
    // SPiRL's prior p(z | s) trains beside FIST's inverse model: both priors fit the detached
    // posterior, so neither changes the VAE, and one pretraining serves FIST and SPiRL.
    c.model.with_state_prior = true;
    c.steps = budget.skill_steps;
    return c;
  }
  DistanceTrainingConfig distance_pretraining(const Budget& budget) const override {
    DistanceTrainingConfig c;
    c.model = DistanceModelConfig::for_state_dim(4);
    c.steps = budget.distance_steps;
    return c;
  }

  std::string data_settings(const std::string& variant, const Budget& budget, uint64_t seed) const override {
    return maze_data_settings(blocked(variant), pointmaze_data_config(budget, seed));
  }
  Dataset generate_data(const std::string& variant, const Budget& budget, uint64_t seed, Progress* progress,
                        const std::string& /*shared_dir*/) const override {
    return generate_maze_data(blocked(variant), pointmaze_data_config(budget, seed), progress);
  }
  std::string demo_settings(const std::string& variant, uint64_t seed) const override {
    const MazeDemoConfig c = demo_config(seed);
    const PointMazeRegion& r = find_region(config_, variant);
    const nlohmann::json s = {{"generator", "pointmaze-demos"}, {"version", kMazeDemoGeneratorVersion},
                              {"layout", maze().to_string()}, {"target", {r.target.row, r.target.col}},
                              {"count", c.count}, {"seed", c.seed}, {"action_noise", c.action_noise},
                              {"min_length", c.min_length}, {"max_episode_steps", c.max_episode_steps},
                              {"max_attempts", c.max_attempts}, {"float64", c.precision == Precision::Float64},
                              {"controller", controller_json(c.controller)}};
    return s.dump();
  }
  Dataset generate_demos(const std::string& variant, uint64_t seed) const override {
    return generate_maze_demos(maze(), find_region(config_, variant).target, demo_config(seed));
  }

  std::vector<EvaluationProtocol> protocols() const override {
    return {{"random", "random starts",
             "'random starts' are uniform free cells (outside the target's cell) drawn from the seed."},
            {"replay", "demos' starts (replay)",
             "'demos' starts (replay)' are the demonstrations' own first states: following a memorised demo from "
             "where it began, a far easier test that is not the paper's protocol."}};
  }
  std::vector<SceneOption> scene_options() const override {
    return {{"layout", "maze the evaluation runs in (a built-in name or a layout file; default large)"},
            {"target", "X,Y target instead of the region's"},
            {"data-layout", "hatch the cells this layout walls off in the pictures (default the region's data layout)"}};
  }
  EvaluationScene scene(const std::string& variant, const std::map<std::string, std::string>& options) const override;
  std::vector<MetricSpec> metrics() const override {
    MetricSpec length{"length", "length", false, MetricSpread::StandardError, 1, 2000, 0};
    MetricSpec success{"success", "success", true, MetricSpread::Deviation, 2, 0, 1};
    return {length, success};
  }
  std::string chart_metric() const override { return "length"; }
  std::string success_metric() const override { return "success"; }

  std::vector<PaperNumber> paper_numbers() const override {
    if (!config_.paper_numbers) return {};
    const char* table4 = "Table 4";
    std::vector<PaperNumber> n = {
        {"left", "fist", "length", 363.87, 18.73, table4},   {"left", "fist", "success", 0.99, 0.03, table4},
        {"right", "fist", "length", 571.21, 38.82, table4},  {"right", "fist", "success", 0.91, 0.07, table4},
        {"bottom", "fist", "length", 359.82, 3.62, table4},  {"bottom", "fist", "success", 1.0, 0.0, table4},
    };
    const double spirl[3][2] = {{1966.7, 0.02}, {2000, 0.0}, {2000, 0.0}};
    const double bc[3][2] = {{1089.76, 0.74}, {1918.99, 0.07}, {1127.47, 0.87}};
    const double oracle_length[3] = {236.00, 280.93, 269.89};
    const auto regions = maze_region_names();
    for (size_t r = 0; r < regions.size(); ++r) {
      for (const char* m : {"spirl", "spirl-prior-ft"}) {
        n.push_back({regions[r], m, "length", spirl[r][0], -1, table4});
        n.push_back({regions[r], m, "success", spirl[r][1], -1, table4});
      }
      n.push_back({regions[r], "bc", "length", bc[r][0], -1, table4});
      n.push_back({regions[r], "bc", "success", bc[r][1], -1, table4});
      n.push_back({regions[r], "fist-oracle", "length", oracle_length[r], -1, "oracle ablation"});
    }
    n.push_back({"bottom", "fist-noisy-data", "length", 621.02, 69.87, "limitation table"});
    n.push_back({"bottom", "fist-noisy-data", "success", 1.0, 0.0, "limitation table"});
    return n;
  }

  std::vector<Method> task_methods() const override {
    return {fist_oracle_method(config_), fist_noisy_data_method(config_)};
  }

  std::string paper_checks(const std::vector<VariantResult>& results) const override;

 private:
  const MazeLayout& maze() const { return config_.maze; }  // where demos and evaluation run
  const MazeLayout& blocked(const std::string& variant) const { return find_region(config_, variant).data_layout; }
  static MazeDemoConfig demo_config(uint64_t seed) {
    MazeDemoConfig c;
    c.seed = seed;
    return c;
  }

  PointMazeTaskConfig config_;
};

std::array<double, 2> parse_target(const std::string& text) {
  const auto comma = text.find(',');
  try {
    if (comma != std::string::npos) {
      size_t used_x = 0, used_y = 0;
      const double x = std::stod(text.substr(0, comma), &used_x), y = std::stod(text.substr(comma + 1), &used_y);
      if (used_x == comma && used_y == text.size() - comma - 1) return {x, y};
    }
  } catch (const std::exception&) {
  }
  throw Error("target: expected X,Y (two numbers separated by a comma), got '" + text + "'");
}

std::string option(const std::map<std::string, std::string>& options, const std::string& name) {
  const auto it = options.find(name);
  return it == options.end() ? std::string() : it->second;
}

EvaluationScene PointMazeTask::scene(const std::string& variant, const std::map<std::string, std::string>& options) const {
  for (const auto& [name, _] : options)
    if (name != "layout" && name != "target" && name != "data-layout")
      throw Error("unknown PointMaze scene option '" + name + "' (expected layout, target or data-layout)");
  check_variant(variant);
  const MazeLayout maze = option(options, "layout").empty() ? this->maze() : MazeLayout::resolve(option(options, "layout"));
  const MazeLayout data_layout =
      option(options, "data-layout").empty() ? blocked(variant) : MazeLayout::resolve(option(options, "data-layout"));
  const std::array<double, 2> target =
      option(options, "target").empty() ? target_of(find_region(config_, variant)) : parse_target(option(options, "target"));
  maze.free_cell_of(target[0], target[1], "target");
  EvaluationScene s;
  auto model = std::make_shared<const PointMazeModel>(maze);
  s.environment = [model] { return std::unique_ptr<Environment>(std::make_unique<PointMaze>(model)); };
  s.scorer = [target] { return std::unique_ptr<EpisodeScorer>(std::make_unique<MazeScorer>(target)); };
  s.starts = [maze, target](const std::string& protocol, const Dataset& demos, int count, uint64_t seed) {
    if (protocol == "random") return maze_random_starts(maze, MazeLayout::cell_of(target[0], target[1]), count, seed);
    if (protocol == "replay") return maze_demo_starts(demos);
    throw Error("unknown PointMaze protocol '" + protocol + "' (expected random or replay)");
  };
  s.reference_name = "waypoint oracle";
  s.reference = [maze, target](int64_t max_batch) {
    return std::unique_ptr<BatchPolicy>(std::make_unique<OraclePolicy>(maze, target, max_batch));
  };
  s.render = [maze, data_layout, target](const Dataset& demos, const Rollouts& rollouts, const std::string& title,
                                         const std::string& path) {
    MazePlotOptions plot;
    char full[256];
    std::snprintf(full, sizeof full, "%s (success %.2f)", title.c_str(), rollouts.summary.metrics.at(1).mean);
    plot.title = full;
    render_maze_rollouts_png(maze, data_layout, target, demos, rollouts, 1, plot, path);
  };
  return s;
}

// The PointMaze-only claims, from random starts (the fair analogue of the paper's fixed starts): the
// limitation table (skills from very noisy data imitate with longer episodes), and FIST's length
// over FIST (oracle)'s from the same starts, which compares with the paper's without its
// (unpublished) start states.
std::string PointMazeTask::paper_checks(const std::vector<VariantResult>& results) const {
  std::string md;
  if (!config_.paper_numbers) return md;
  const std::vector<PaperNumber> paper = paper_numbers();
  char line[512];
  for (const auto& r : results) {
    const MethodResult* fist = r.find("fist");
    const PaperNumber* paper_fist_length = paper_number(paper, r.variant, "fist", "length");
    if (!fist || !paper_fist_length) continue;
    const size_t random = static_cast<size_t>(std::find(r.protocols.begin(), r.protocols.end(), "random") - r.protocols.begin());
    const size_t length = metric_index(metrics(), "length"), success = metric_index(metrics(), "success");
    if (random >= r.protocols.size()) continue;
    const double paper_fist = paper_fist_length->value;
    // Beyond the paper: from random starts, against the waypoint oracle from the same starts.
    if (!r.reference.empty()) {
      const double oracle = r.reference.at(random).metrics.at(length).mean;
      for (const char* name : {"fist", "fist-anywhere"}) {
        const MethodResult* m = r.find(name);
        if (!m || oracle <= 0) continue;
        const double l = m->across(random, length).mean, s = m->across(random, success).mean;
        std::snprintf(line, sizeof line,
                      "- %s: %s from random starts: success %.2f, %.1f steps = %.2fx the waypoint oracle's %.1f "
                      "from the same starts%s\n",
                      r.variant.c_str(), name, s, l, l / oracle, oracle,
                      s >= 0.95 && l <= 1.3 * oracle ? " (within 1.3x the oracle at success >= 0.95)" : "");
        md += line;
      }
    }
    const MethodResult* noisy = r.find("fist-noisy-data");
    const PaperNumber* paper_noisy = paper_number(paper, r.variant, "fist-noisy-data", "length");
    if (noisy && paper_noisy) {
      const bool longer = noisy->across(random, length).mean > fist->across(random, length).mean;
      std::snprintf(line, sizeof line,
                    "- %s: FIST on noisy skill data takes %.1f steps (success %.2f) against FIST's %.1f, random "
                    "starts; the paper: %.2f against %.2f%s\n",
                    r.variant.c_str(), noisy->across(random, length).mean, noisy->across(random, success).mean,
                    fist->across(random, length).mean, paper_noisy->value, paper_fist,
                    longer ? ", longer as the paper found" : ": not longer here, which disagrees with the paper");
      md += line;
    }
    const MethodResult* oracle = r.find("fist-oracle");
    const PaperNumber* paper_oracle_length = paper_number(paper, r.variant, "fist-oracle", "length");
    if (oracle && paper_oracle_length && oracle->across(random, success).mean >= 0.5 &&
        fist->across(random, success).mean >= 0.5) {
      const double paper_oracle = paper_oracle_length->value;
      const double f = fist->across(random, length).mean, o = oracle->across(random, length).mean;
      const double ours = f / o, theirs = paper_fist / paper_oracle;
      std::snprintf(line, sizeof line,
                    "- %s: FIST takes %.2fx the steps of FIST (oracle) from the same random starts (%.1f / %.1f); the "
                    "paper's FIST %.2fx (%.2f / %.2f)%s\n",
                    r.variant.c_str(), ours, f, o, theirs, paper_fist, paper_oracle,
                    ours <= theirs ? ": as close to the oracle as the paper's, or closer"
                                   : ": further from the oracle than the paper's");
      md += line;
      if (std::fabs(o - paper_oracle) > 0.25 * paper_oracle) {
        std::snprintf(line, sizeof line,
                      "- %s: FIST (oracle) itself takes %.1f steps here against the paper's %.2f, so the paper's "
                      "start states are %s the goal than ours and raw lengths do not compare\n",
                      r.variant.c_str(), o, paper_oracle, o > paper_oracle ? "closer to" : "further from");
        md += line;
      }
    }
  }
  return md;
}

}  // namespace

std::string maze_data_settings(const MazeLayout& layout, const MazeDataConfig& c) {
  const nlohmann::json s = {{"generator", "pointmaze-data"}, {"version", kMazeDataGeneratorVersion},
                            {"layout", layout.to_string()}, {"transitions", c.transitions}, {"seed", c.seed},
                            {"action_noise", c.action_noise}, {"max_episode_steps", c.max_episode_steps},
                            {"float64", c.precision == Precision::Float64}, {"controller", controller_json(c.controller)}};
  return s.dump();
}

std::vector<std::vector<double>> maze_random_starts(const MazeLayout& layout, MazeCell target, int count, uint64_t seed) {
  PointMaze env(layout);
  std::vector<std::vector<double>> starts;
  for (uint64_t k = 0; static_cast<int>(starts.size()) < count; ++k) {
    env.reset(derive_seed(seed, 7000 + k));
    const auto p = env.position();
    if (MazeLayout::cell_of(p[0], p[1]) == target) continue;
    const auto v = env.velocity();
    starts.push_back({p[0], p[1], v[0], v[1]});
  }
  return starts;
}

std::vector<std::vector<double>> maze_demo_starts(const Dataset& demos) {
  if (demos.observation_dim() != 4)
    throw Error("PointMaze demo start states need 4-dimensional observations (x, y, vx, vy), got " +
                std::to_string(demos.observation_dim()));
  std::vector<std::vector<double>> starts;
  for (const auto& e : split_episodes(demos)) {
    const double* o = demos.observations.row(e.begin);
    starts.push_back({o[0], o[1], o[2], o[3]});
  }
  return starts;
}

PointMazeTaskConfig paper_pointmaze_config() {
  PointMazeTaskConfig c;
  c.maze = MazeLayout::builtin("large");
  c.regions = paper_maze_task_regions();
  c.paper_numbers = true;
  return c;
}

const PointMazeRegion& find_region(const PointMazeTaskConfig& task, const std::string& name) {
  return find_maze_task_region(task.name, task.regions, name);
}

std::unique_ptr<Task> make_pointmaze_task(PointMazeTaskConfig config) {
  return std::make_unique<PointMazeTask>(std::move(config));
}

}  // namespace fist
