#include "fist/tasks/antmaze/antmaze_data.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/rng.h"
#include "fist/data/hdf5_io.h"
#include "fist/data/shard_generation.h"
#include "fist/tasks/antmaze/ant_maze.h"

namespace fist {

namespace fs = std::filesystem;

namespace {

constexpr int kObs = AntMaze::kQpos + AntMaze::kQvel;

Dataset empty_antmaze_dataset(int64_t rows, Precision precision) {
  Dataset d;
  d.precision = precision;
  d.observations = Array2D(rows, kObs);
  d.actions = Array2D(rows, AntMaze::kActions);
  d.rewards.assign(static_cast<size_t>(rows), 0.0);
  d.terminals.assign(static_cast<size_t>(rows), 0);
  d.timeouts.assign(static_cast<size_t>(rows), 0);
  d.infos["goal"] = Array2D(rows, 2);
  d.infos["qpos"] = Array2D(rows, AntMaze::kQpos);
  d.infos["qvel"] = Array2D(rows, AntMaze::kQvel);
  d.infos["fallen"] = Array2D(rows, 1);
  return d;
}

// Writes row t: the observation before the step, the action taken, the goal and the flags' inputs.
struct RowWriter {
  Dataset& data;
  Array2D& goal;
  Array2D& qpos;
  Array2D& qvel;
  Array2D& fallen;
  bool float32;
  explicit RowWriter(Dataset& d)
      : data(d),
        goal(d.infos["goal"]),
        qpos(d.infos["qpos"]),
        qvel(d.infos["qvel"]),
        fallen(d.infos["fallen"]),
        float32(d.precision == Precision::Float32) {}

  double store(double v) const { return float32 ? static_cast<double>(static_cast<float>(v)) : v; }

  void write(int64_t t, const double* obs, const double* action, const std::array<double, 2>& target) {
    double* o = data.observations.row(t);
    for (int k = 0; k < kObs; ++k) o[k] = store(obs[k]);
    for (int k = 0; k < AntMaze::kQpos; ++k) qpos.at(t, k) = o[k];
    for (int k = 0; k < AntMaze::kQvel; ++k) qvel.at(t, k) = o[AntMaze::kQpos + k];
    for (int k = 0; k < AntMaze::kActions; ++k) data.actions.at(t, k) = store(action[k]);
    goal.at(t, 0) = store(target[0]);
    goal.at(t, 1) = store(target[1]);
    // From the stored values, so that a file's rewards and flags agree with its own numbers.
    data.rewards[t] = std::hypot(o[0] - goal.at(t, 0), o[1] - goal.at(t, 1)) <= AntMaze::kSuccessRadius ? 1.0 : 0.0;
    fallen.at(t, 0) = o[2] < AntMaze::kFallenHeight ? 1.0 : 0.0;
  }
};

void add_noise(double* action, double noise, Rng& rng) {
  if (noise <= 0) return;
  for (int k = 0; k < AntMaze::kActions; ++k) action[k] = std::clamp(action[k] + noise * rng.normal(), -1.0, 1.0);
}

std::array<double, 2> point_in_cell(const MazeCell& c, Rng& rng) {
  const auto centre = AntMazeGrid::centre(c);
  return {centre[0] + rng.uniform(0.0, 1.0), centre[1] + rng.uniform(0.0, 1.0)};
}

std::string three_digits(size_t i) {
  char b[24];
  std::snprintf(b, sizeof b, "%03zu", i);
  return b;
}

}  // namespace

Dataset generate_antmaze_episodes(const std::shared_ptr<const AntMazeModel>& model, int64_t first, int64_t count,
                                  uint64_t seed, const AntMazeEpisodeConfig& config,
                                  const std::function<void()>& on_episode) {
  if (count <= 0) throw Error("AntMaze data: episodes must be positive, got " + std::to_string(count));
  if (config.rows < 2) throw Error("AntMaze data: rows per episode must be >= 2, got " + std::to_string(config.rows));
  const MazeLayout& layout = model->layout();
  const auto& cells = layout.free_cells();
  if (cells.size() < 2) throw Error("AntMaze data: maze '" + layout.name() + "' needs at least two free cells");
  const AntNavigator navigator(layout, config.navigator);
  AntMaze env(model);
  Dataset data = empty_antmaze_dataset(count * config.rows, config.precision);
  RowWriter writer(data);
  double obs[kObs], action[AntMaze::kActions];
  int64_t t = 0;
  for (int64_t e = first; e < first + count; ++e) {
    Rng rng(derive_seed(seed, static_cast<uint64_t>(e)));
    env.reset_in_random_cell(rng);
    const MazeCell start = AntMazeGrid::cell_of(env.position()[0], env.position()[1]);
    MazeCell goal_cell = start;
    while (goal_cell == start) goal_cell = cells[rng.below(cells.size())];
    const auto goal = point_in_cell(goal_cell, rng);
    for (int r = 0; r < config.rows; ++r, ++t) {
      env.observation(obs);
      navigator.act(obs, goal, action);
      add_noise(action, config.action_noise, rng);
      writer.write(t, obs, action, goal);
      env.step(action);
    }
    data.timeouts[static_cast<size_t>(t - 1)] = 1;
    env.observation(obs);
    add_final_observation(data, obs);
    if (on_episode) on_episode();
  }
  return data;
}

AntMazeDataSummary generate_antmaze_dataset(const MazeLayout& layout, const std::string& dir,
                                            const AntMazeDataConfig& config) {
  if (config.episodes <= 0) throw Error("AntMaze data: episodes must be positive, got " + std::to_string(config.episodes));
  if (config.episodes_per_shard <= 0)
    throw Error("AntMaze data: episodes per shard must be positive, got " + std::to_string(config.episodes_per_shard));
  const auto start = std::chrono::steady_clock::now();
  const auto model = std::make_shared<const AntMazeModel>(layout);
  const AntMazeEpisodeConfig& e = config.episode;
  const AntNavigatorConfig& n = e.navigator;
  const nlohmann::json settings = {
      {"generator_version", kAntMazeDataGeneratorVersion},
      {"layout", layout.to_string()},
      {"episodes", config.episodes},
      {"episodes_per_shard", config.episodes_per_shard},
      {"seed", config.seed},
      {"rows_per_episode", e.rows},
      {"action_noise", e.action_noise},
      {"precision", e.precision == Precision::Float32 ? "float32" : "float64"},
      {"navigator",
       {{"reach_radius", n.reach_radius},
        {"stand_radius", n.stand_radius},
        {"hip_amplitude", n.gait.hip_amplitude},
        {"frequency", n.gait.frequency},
        {"phase_lead", n.gait.phase_lead},
        {"ankle_stance", n.gait.ankle_stance},
        {"ankle_swing", n.gait.ankle_swing},
        {"turn_gain", n.gait.turn_gain},
        {"p_gain", n.gait.p_gain},
        {"d_gain", n.gait.d_gain}}}};
  const int64_t shards = (config.episodes + config.episodes_per_shard - 1) / config.episodes_per_shard;
  ShardPlan plan;
  plan.dir = dir;
  plan.settings_json = settings.dump();
  for (int64_t s = 0; s < shards; ++s) {
    plan.names.push_back(three_digits(static_cast<size_t>(s)));
    plan.units.push_back(std::min(config.episodes_per_shard, config.episodes - s * config.episodes_per_shard));
  }
  plan.workers = config.workers;
  plan.gzip = config.gzip;
  plan.label = "AntMaze data";
  plan.progress = config.progress;
  const ShardRun run = generate_shards(plan, [&](size_t s, const std::function<void()>& count) {
    const int64_t first = static_cast<int64_t>(s) * config.episodes_per_shard;
    const int64_t episodes = std::min(config.episodes_per_shard, config.episodes - first);
    return generate_antmaze_episodes(model, first, episodes, config.seed, e, count);
  });

  std::vector<Dataset> parts;
  for (const auto& p : run.paths) parts.push_back(read_d4rl(p));
  const Dataset all = concatenate(parts);
  parts.clear();
  WriteOptions w;
  w.gzip = config.gzip;
  w.layout = config.layout;
  w.action_low.assign(AntMaze::kActions, -AntMaze::kActionLimit);  // AntMaze::action_range
  w.action_high.assign(AntMaze::kActions, AntMaze::kActionLimit);
  write_dataset(dataset_path(dir, "antmaze_data", config.layout), all, w);

  AntMazeDataSummary summary;
  summary.rows = all.size();
  summary.shards_made = run.made;
  summary.shards_kept = run.kept;
  const Array2D& fallen = all.infos.at("fallen");
  int64_t steps_to_goal = 0;
  for (const auto& ep : split_episodes(all)) {
    ++summary.episodes;
    int64_t first_reward = -1;
    bool fell = false;
    for (int64_t r = ep.begin; r < ep.end; ++r) {
      if (first_reward < 0 && all.rewards[static_cast<size_t>(r)] > 0) first_reward = r - ep.begin;
      fell = fell || fallen.at(r, 0) > 0;
    }
    if (first_reward >= 0) {
      ++summary.reached;
      steps_to_goal += first_reward;
    }
    summary.fell += fell ? 1 : 0;
  }
  summary.mean_steps_to_goal = summary.reached ? static_cast<double>(steps_to_goal) / summary.reached : 0.0;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const nlohmann::json json = {{"settings", settings},
                               {"rows", summary.rows},
                               {"episodes", summary.episodes},
                               {"episodes_reaching_goal", summary.reached},
                               {"episodes_with_fall", summary.fell},
                               {"mean_steps_to_goal", summary.mean_steps_to_goal},
                               {"shards_made", summary.shards_made},
                               {"shards_kept", summary.shards_kept},
                               {"seconds", summary.seconds}};
  summary.json = json.dump(2) + "\n";
  write_text_atomically((fs::path(dir) / "summary.json").string(), summary.json);
  return summary;
}

Dataset generate_antmaze_demos(const MazeLayout& layout, const MazeLayout& start_layout, const MazeCell& target_cell,
                               const AntMazeDemoConfig& config) {
  if (!layout.is_free(target_cell))
    throw Error("AntMaze demos: target cell (" + std::to_string(target_cell.row) + ", " +
                std::to_string(target_cell.col) + ") is a wall in maze '" + layout.name() + "'");
  if (config.count <= 0) throw Error("AntMaze demos: count must be positive, got " + std::to_string(config.count));
  if (start_layout.rows() != layout.rows() || start_layout.cols() != layout.cols())
    throw Error("AntMaze demos: start layout '" + start_layout.name() + "' is not the size of maze '" + layout.name() +
                "'");
  std::vector<MazeCell> starts;
  for (const auto& c : start_layout.free_cells())
    if (layout.is_free(c) && c != target_cell) starts.push_back(c);
  if (starts.empty()) throw Error("AntMaze demos: no start cell outside the region in '" + start_layout.name() + "'");
  const auto model = std::make_shared<const AntMazeModel>(layout);
  const AntNavigator navigator(layout, config.navigator);
  AntMaze env(model);
  const std::array<double, 2> goal = AntMazeGrid::centre(target_cell);
  env.set_target(goal[0], goal[1]);
  std::vector<Dataset> demos;
  std::vector<double> obs_buf, act_buf;
  double obs[kObs], action[AntMaze::kActions];
  for (int attempt = 0; attempt < config.max_attempts && static_cast<int>(demos.size()) < config.count; ++attempt) {
    Rng rng(derive_seed(config.seed, static_cast<uint64_t>(attempt)));
    const MazeCell c = starts[rng.below(starts.size())];
    const auto p = point_in_cell(c, rng);
    env.reset_at(p[0], p[1], rng);
    obs_buf.clear();
    act_buf.clear();
    bool arrived = false;
    for (int t = 0; t < config.max_steps; ++t) {
      env.observation(obs);
      navigator.act(obs, goal, action);
      add_noise(action, config.action_noise, rng);
      obs_buf.insert(obs_buf.end(), obs, obs + kObs);
      act_buf.insert(act_buf.end(), action, action + AntMaze::kActions);
      if (env.success()) {
        arrived = true;
        break;
      }
      env.step(action);
    }
    const int64_t length = static_cast<int64_t>(act_buf.size() / AntMaze::kActions);
    if (!arrived || length < config.min_length) continue;
    // The last action is carried out for the final observation.
    env.step(action);
    env.observation(obs);
    Dataset demo = empty_antmaze_dataset(length, config.precision);
    RowWriter writer(demo);
    for (int64_t t = 0; t < length; ++t) writer.write(t, &obs_buf[kObs * t], &act_buf[AntMaze::kActions * t], goal);
    demo.terminals[static_cast<size_t>(length - 1)] = 1;
    add_final_observation(demo, obs);
    demos.push_back(std::move(demo));
  }
  if (static_cast<int>(demos.size()) < config.count)
    throw Error("AntMaze demos: found only " + std::to_string(demos.size()) + " of " + std::to_string(config.count) +
                " demos of at least " + std::to_string(config.min_length) + " steps in " +
                std::to_string(config.max_attempts) + " attempts: lower --min-length");
  return concatenate(demos);
}

}  // namespace fist
