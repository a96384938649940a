#pragma once
// The paper's PointMaze evaluation protocol (Table 4; FACTS 4): fixed start states drawn from a
// seed, each run several times; an episode ends on success (within 0.5 of the target) or at the
// cap, and a failed episode counts the cap as its length. Reported as the paper does: mean episode
// length with its standard error across runs, success rate with its standard deviation across runs.
// Episodes run many at once, with the policy batched across them.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fist/agents/batch_policy.h"
#include "fist/envs/maze_layout.h"
#include "fist/evaluation/maze_plot.h"

namespace fist {

class Progress;

struct MazeEvaluationConfig {
  int starts = 10;       // fixed start states
  int runs = 10;         // runs of every start
  int max_steps = 2000;  // episode cap
  uint64_t seed = 0;     // start states and the policy's per-episode seeds derive from it
  std::array<double, 2> target{0.0, 0.0};
  bool record_paths = true;
  // When not empty: these start states (x, y, vx, vy) instead of drawn ones (`starts` is ignored),
  // e.g. the demos' first states.
  std::vector<std::array<double, 4>> given_starts;
};

struct EpisodeOutcome {
  int start = 0, run = 0;
  int length = 0;  // steps taken; max_steps when it failed
  bool success = false;
  Path2D path;     // positions visited (when recorded)
};

struct EvaluationSummary {
  int episodes = 0;
  double mean_length = 0, length_stderr = 0;  // stderr: sample std of the runs' means / sqrt(runs)
  double success_rate = 0, success_std = 0;   // std: population std of the runs' success rates
};

struct MazeEvaluation {
  MazeEvaluationConfig config;
  std::vector<std::array<double, 4>> start_states;  // (x, y, vx, vy)
  std::vector<EpisodeOutcome> episodes;             // start-major: start s, run r at s * runs + r
  EvaluationSummary summary;
  int64_t env_steps = 0;
  double wall_seconds = 0;
};

// The fixed start states: uniform free cells (not the target's cell) with D4RL's reset noise, or
// the given ones.
std::vector<std::array<double, 4>> maze_start_states(const MazeLayout& layout, const MazeEvaluationConfig& config);

// The first state of every episode of `demos`, as start states.
std::vector<std::array<double, 4>> demo_start_states(const Dataset& demos);

MazeEvaluation evaluate_maze(const MazeLayout& layout, BatchPolicy& policy, const MazeEvaluationConfig& config,
                             Progress* progress = nullptr);

EvaluationSummary summarize(const std::vector<EpisodeOutcome>& episodes, int runs);

// Writes the config, summary and per-episode results as JSON, and one CSV row per episode; an
// empty path skips that file.
void write_evaluation(const MazeEvaluation& evaluation, const std::string& json_path, const std::string& csv_path);

// A picture of `layout` with the demos and the first run's rollout from every start; cells free in
// `layout` but walls in `data_layout` (when given) are hatched.
void render_rollouts_png(const MazeLayout& layout, const MazeLayout* data_layout, const Dataset& demos,
                         const MazeEvaluation& evaluation, const std::string& title, const std::string& path);

}  // namespace fist
