#include "fist/tasks/pointmaze/maze_data.h"

#include <algorithm>
#include <cmath>

#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/tasks/pointmaze/point_maze.h"

namespace fist {
namespace {

// Writes one row: observation, action, reward and infos; the flags are set by the caller.
struct RowWriter {
  Dataset& data;
  Array2D& goal;
  Array2D& qpos;
  Array2D& qvel;
  explicit RowWriter(Dataset& d)
      : data(d), goal(d.infos["goal"]), qpos(d.infos["qpos"]), qvel(d.infos["qvel"]) {}

  void write(int64_t t, const double obs[4], const double action[2], const std::array<double, 2>& target,
             bool float32) {
    auto store = [float32](double v) { return float32 ? static_cast<double>(static_cast<float>(v)) : v; };
    double* o = data.observations.row(t);
    for (int k = 0; k < 4; ++k) o[k] = store(obs[k]);
    for (int k = 0; k < 2; ++k) {
      data.actions.at(t, k) = store(action[k]);
      goal.at(t, k) = store(target[k]);
      qpos.at(t, k) = store(obs[k]);
      qvel.at(t, k) = store(obs[2 + k]);
    }
    data.rewards[t] = std::hypot(obs[0] - target[0], obs[1] - target[1]) <= PointMaze::kSuccessRadius ? 1.0 : 0.0;
  }
};

Dataset empty_maze_dataset(int64_t rows, Precision precision) {
  Dataset d;
  d.precision = precision;
  d.observations = Array2D(rows, 4);
  d.actions = Array2D(rows, 2);
  d.rewards.assign(static_cast<size_t>(rows), 0.0);
  d.terminals.assign(static_cast<size_t>(rows), 0);
  d.timeouts.assign(static_cast<size_t>(rows), 0);
  d.infos["goal"] = Array2D(rows, 2);
  d.infos["qpos"] = Array2D(rows, 2);
  d.infos["qvel"] = Array2D(rows, 2);
  return d;
}

std::array<double, 2> random_goal(const MazeLayout& layout, Rng& rng) {
  const auto& cells = layout.free_cells();
  const MazeCell c = cells[rng.below(cells.size())];
  const double x = c.row + rng.uniform(-0.1, 0.1);
  const double y = c.col + rng.uniform(-0.1, 0.1);
  return {x, y};
}

void add_noise(double action[2], double noise, Rng& rng) {
  for (int k = 0; k < 2; ++k) action[k] = std::clamp(action[k] + noise * rng.normal(), -1.0, 1.0);
}

}  // namespace

Dataset generate_maze_data(const MazeLayout& layout, const MazeDataConfig& config, Progress* progress) {
  if (config.transitions <= 0)
    throw Error("transitions must be positive, got " + std::to_string(config.transitions));
  if (config.max_episode_steps <= 0)
    throw Error("max episode steps must be positive, got " + std::to_string(config.max_episode_steps));
  const int64_t n = config.transitions;
  Dataset data = empty_maze_dataset(n, config.precision);
  RowWriter writer(data);
  const bool float32 = config.precision == Precision::Float32;

  Rng rng(config.seed);
  PointMaze env(layout);
  WaypointController controller(layout, config.controller);
  env.set_target(0, 0);
  const auto first_goal = random_goal(layout, rng);
  env.reset(derive_seed(config.seed, 1));
  env.set_target(first_goal[0], first_goal[1]);

  double obs[4], action[2];
  int episode_steps = 0;
  for (int64_t t = 0; t < n; ++t) {
    env.observation(obs);
    bool done = controller.act({obs[0], obs[1]}, {obs[2], obs[3]}, env.target(), rng, action);
    add_noise(action, config.action_noise, rng);
    if (episode_steps >= config.max_episode_steps) done = true;
    writer.write(t, obs, action, env.target(), float32);
    data.timeouts[t] = done ? 1 : 0;
    env.step(action);
    ++episode_steps;
    if (done || t + 1 == n) {
      // The episode's final observation: the state its last action led to (the next one starts there).
      double next[4];
      env.observation(next);
      add_final_observation(data, next);
    }
    if (done) {
      const auto goal = random_goal(layout, rng);
      env.set_target(goal[0], goal[1]);
      episode_steps = 0;
    }
    if (progress) progress->update(t + 1);
  }
  data.timeouts[n - 1] = 1;  // the last episode ends with the data
  return data;
}

Dataset generate_maze_demos(const MazeLayout& layout, const MazeCell& target_cell, const MazeDemoConfig& config) {
  if (!layout.is_free(target_cell))
    throw Error("demo target cell (" + std::to_string(target_cell.row) + ", " + std::to_string(target_cell.col) +
                ") is a wall in maze '" + layout.name() + "'");
  if (config.count <= 0) throw Error("demo count must be positive, got " + std::to_string(config.count));
  Rng rng(config.seed);
  PointMaze env(layout);
  WaypointController controller(layout, config.controller);
  std::vector<Dataset> demos;
  std::vector<double> obs_buf, act_buf;
  double obs[4], action[2];
  for (int attempt = 0; attempt < config.max_attempts && static_cast<int>(demos.size()) < config.count; ++attempt) {
    env.reset(derive_seed(config.seed, 1000 + static_cast<uint64_t>(attempt)));
    const double tx = target_cell.row + rng.uniform(-0.1, 0.1);
    const double ty = target_cell.col + rng.uniform(-0.1, 0.1);
    env.set_target(tx, ty);
    controller.clear();
    obs_buf.clear();
    act_buf.clear();
    bool arrived = false;
    for (int t = 0; t < config.max_episode_steps; ++t) {
      env.observation(obs);
      const bool done = controller.act({obs[0], obs[1]}, {obs[2], obs[3]}, env.target(), rng, action);
      add_noise(action, config.action_noise, rng);
      obs_buf.insert(obs_buf.end(), obs, obs + 4);
      act_buf.insert(act_buf.end(), action, action + 2);
      if (done) {
        arrived = true;
        break;
      }
      env.step(action);
    }
    const int64_t length = static_cast<int64_t>(act_buf.size() / 2);
    if (!arrived || length < config.min_length) continue;
    // The last action (the one that found the goal reached) is carried out for the final observation.
    double final_observation[4];
    env.step(action);
    env.observation(final_observation);
    Dataset demo = empty_maze_dataset(length, config.precision);
    RowWriter writer(demo);
    for (int64_t t = 0; t < length; ++t) writer.write(t, &obs_buf[4 * t], &act_buf[2 * t], env.target(),
                                                      config.precision == Precision::Float32);
    demo.terminals[length - 1] = 1;
    add_final_observation(demo, final_observation);
    demos.push_back(std::move(demo));
  }
  if (static_cast<int>(demos.size()) < config.count)
    throw Error("found only " + std::to_string(demos.size()) + " of " + std::to_string(config.count) +
                " demos of at least " + std::to_string(config.min_length) + " steps in " +
                std::to_string(config.max_attempts) + " attempts: lower --min-length");
  return concatenate(demos);
}

}  // namespace fist
