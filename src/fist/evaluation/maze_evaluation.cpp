#include "fist/evaluation/maze_evaluation.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/common/rng.h"
#include "fist/envs/point_maze.h"

namespace fist {

std::vector<std::array<double, 4>> maze_start_states(const MazeLayout& layout, const MazeEvaluationConfig& config) {
  if (!config.given_starts.empty()) return config.given_starts;
  PointMaze env(layout);
  const MazeCell target_cell = MazeLayout::cell_of(config.target[0], config.target[1]);
  std::vector<std::array<double, 4>> starts;
  for (uint64_t k = 0; static_cast<int>(starts.size()) < config.starts; ++k) {
    env.reset(derive_seed(config.seed, 7000 + k));
    const auto p = env.position();
    if (MazeLayout::cell_of(p[0], p[1]) == target_cell) continue;
    const auto v = env.velocity();
    starts.push_back({p[0], p[1], v[0], v[1]});
  }
  return starts;
}

std::vector<std::array<double, 4>> demo_start_states(const Dataset& demos) {
  if (demos.observation_dim() < 4) throw Error("demo start states need 4-dimensional PointMaze observations");
  std::vector<std::array<double, 4>> starts;
  for (const auto& e : split_episodes(demos)) {
    const double* o = demos.observations.row(e.begin);
    starts.push_back({o[0], o[1], o[2], o[3]});
  }
  return starts;
}

EvaluationSummary summarize(const std::vector<EpisodeOutcome>& episodes, int runs) {
  EvaluationSummary s;
  s.episodes = static_cast<int>(episodes.size());
  if (episodes.empty() || runs <= 0) return s;
  std::vector<double> run_length(static_cast<size_t>(runs), 0.0), run_success(static_cast<size_t>(runs), 0.0);
  std::vector<int> run_count(static_cast<size_t>(runs), 0);
  for (const auto& e : episodes) {
    run_length[static_cast<size_t>(e.run)] += e.length;
    run_success[static_cast<size_t>(e.run)] += e.success ? 1.0 : 0.0;
    run_count[static_cast<size_t>(e.run)]++;
  }
  for (int r = 0; r < runs; ++r) {
    run_length[static_cast<size_t>(r)] /= std::max(1, run_count[static_cast<size_t>(r)]);
    run_success[static_cast<size_t>(r)] /= std::max(1, run_count[static_cast<size_t>(r)]);
  }
  auto mean = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m += x;
    return m / static_cast<double>(v.size());
  };
  auto sum_sq = [](const std::vector<double>& v, double m) {
    double s2 = 0;
    for (double x : v) s2 += (x - m) * (x - m);
    return s2;
  };
  s.mean_length = mean(run_length);
  s.success_rate = mean(run_success);
  s.length_stderr = runs > 1 ? std::sqrt(sum_sq(run_length, s.mean_length) / (runs - 1)) / std::sqrt(runs) : 0.0;
  s.success_std = std::sqrt(sum_sq(run_success, s.success_rate) / runs);
  return s;
}

MazeEvaluation evaluate_maze(const MazeLayout& layout, BatchPolicy& policy, const MazeEvaluationConfig& config,
                             Progress* progress) {
  if (config.starts < 1 || config.runs < 1 || config.max_steps < 1)
    throw Error("evaluation: starts, runs and max steps must all be positive");
  const auto clock_start = std::chrono::steady_clock::now();
  MazeEvaluation result;
  result.config = config;
  result.start_states = maze_start_states(layout, config);
  result.config.starts = static_cast<int>(result.start_states.size());
  const int total = result.config.starts * config.runs;
  result.episodes.resize(static_cast<size_t>(total));

  // Each slot runs one episode at a time and takes the next one from the queue when it ends.
  const int64_t slots = std::min<int64_t>(policy.max_batch(), total);
  auto model = std::make_shared<PointMazeModel>(layout);
  std::vector<std::unique_ptr<PointMaze>> envs;
  for (int64_t b = 0; b < slots; ++b) envs.push_back(std::make_unique<PointMaze>(model));
  std::vector<int> episode_of(static_cast<size_t>(slots), -1), steps(static_cast<size_t>(slots), 0);
  std::vector<double> obs(static_cast<size_t>(slots * 4)), actions(static_cast<size_t>(slots * 2));
  int next_episode = 0, finished = 0;

  auto start_episode = [&](int64_t b) {
    if (next_episode >= total) {
      episode_of[static_cast<size_t>(b)] = -1;
      return;
    }
    const int e = next_episode++;
    EpisodeOutcome& out = result.episodes[static_cast<size_t>(e)];
    out.start = e / config.runs;
    out.run = e % config.runs;
    const auto& s = result.start_states[static_cast<size_t>(out.start)];
    envs[static_cast<size_t>(b)]->reset_to(s[0], s[1], s[2], s[3]);
    envs[static_cast<size_t>(b)]->set_target(config.target[0], config.target[1]);
    policy.reset(b, derive_seed(config.seed, static_cast<uint64_t>(e)));
    episode_of[static_cast<size_t>(b)] = e;
    steps[static_cast<size_t>(b)] = 0;
    if (config.record_paths) out.path.push_back({s[0], s[1]});
  };
  for (int64_t b = 0; b < slots; ++b) start_episode(b);

  while (finished < total) {
    int64_t active = 0;  // slots 0..active-1 are stepped
    for (int64_t b = 0; b < slots; ++b)
      if (episode_of[static_cast<size_t>(b)] >= 0) active = b + 1;
    for (int64_t b = 0; b < active; ++b) envs[static_cast<size_t>(b)]->observation(&obs[static_cast<size_t>(4 * b)]);
    policy.act_batch(active, obs.data(), actions.data());
    for (int64_t b = 0; b < active; ++b) {
      const int e = episode_of[static_cast<size_t>(b)];
      if (e < 0) continue;
      PointMaze& env = *envs[static_cast<size_t>(b)];
      env.step(&actions[static_cast<size_t>(2 * b)]);
      ++result.env_steps;
      int& t = steps[static_cast<size_t>(b)];
      ++t;
      EpisodeOutcome& out = result.episodes[static_cast<size_t>(e)];
      if (config.record_paths) out.path.push_back(env.position());
      const bool success = env.success();
      if (success || t >= config.max_steps) {
        out.success = success;
        out.length = success ? t : config.max_steps;
        ++finished;
        if (progress) progress->update(finished);
        start_episode(b);
      }
    }
  }
  result.summary = summarize(result.episodes, config.runs);
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  return result;
}

void write_evaluation(const MazeEvaluation& ev, const std::string& json_path, const std::string& csv_path) {
  nlohmann::json episodes = nlohmann::json::array();
  std::ostringstream csv;
  csv << "start,run,length,success\n";
  for (const auto& e : ev.episodes) {
    episodes.push_back({{"start", e.start}, {"run", e.run}, {"length", e.length}, {"success", e.success}});
    csv << e.start << ',' << e.run << ',' << e.length << ',' << (e.success ? 1 : 0) << '\n';
  }
  nlohmann::json starts = nlohmann::json::array();
  for (const auto& s : ev.start_states) starts.push_back({s[0], s[1], s[2], s[3]});
  const auto& c = ev.config;
  nlohmann::json j = {
      {"config",
       {{"starts", c.starts}, {"runs", c.runs}, {"max_steps", c.max_steps}, {"seed", c.seed}, {"target", {c.target[0], c.target[1]}}}},
      {"summary",
       {{"episodes", ev.summary.episodes},
        {"mean_length", ev.summary.mean_length},
        {"length_stderr", ev.summary.length_stderr},
        {"success_rate", ev.summary.success_rate},
        {"success_std", ev.summary.success_std}}},
      {"env_steps", ev.env_steps},
      {"wall_seconds", ev.wall_seconds},
      {"env_steps_per_second", ev.wall_seconds > 0 ? ev.env_steps / ev.wall_seconds : 0.0},
      {"start_states", starts},
      {"episodes", episodes},
  };
  if (!json_path.empty()) write_text_atomically(json_path, j.dump(2) + "\n");
  if (!csv_path.empty()) write_text_atomically(csv_path, csv.str());
}

void render_rollouts_png(const MazeLayout& layout, const MazeLayout* data_layout, const Dataset& demos,
                         const MazeEvaluation& evaluation, const std::string& title, const std::string& path) {
  std::vector<Path2D> rollouts;
  for (const auto& e : evaluation.episodes)
    if (e.run == 0) rollouts.push_back(e.path);
  MazePlotOptions plot;
  plot.title = title;
  plot.targets.push_back(evaluation.config.target);
  if (data_layout) {
    for (const auto& c : layout.free_cells())
      if (data_layout->is_wall(c.row, c.col)) plot.shaded_cells.push_back(c);
    plot.shaded_label = "walled off in the offline data (" + data_layout->name() + ")";
  }
  render_maze_png(layout,
                  {{"demonstrations", episode_paths(demos, split_episodes(demos), 100), {0.85, 0.2, 0.15, 0.9}, 2.4, true},
                   {"rollouts (run 0)", rollouts, {0.1, 0.55, 0.3, 0.85}, 1.8, true}},
                  plot, path);
}

}  // namespace fist
