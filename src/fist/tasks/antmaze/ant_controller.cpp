#include "fist/tasks/antmaze/ant_controller.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/common/rng.h"

#include "fist/tasks/antmaze/ant_maze.h"

namespace fist {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHipLimit = 30.0 * kPi / 180.0;
constexpr double kAnkleLow = 30.0 * kPi / 180.0, kAnkleHigh = 70.0 * kPi / 180.0;

// Leg n (1-4) sits at 45 + 90 (n - 1) degrees; a positive hip angle moves its foot along the
// tangent (-sin, cos). Legs 1 and 3 form one diagonal pair, 2 and 4 the other, half a cycle apart.
// Ankles of legs 1 and 4 bend through positive angles, of legs 2 and 3 through negative ones.
struct LegGeometry {
  double tangent_x, tangent_y;
  double pair;        // +1 or -1
  double ankle_sign;  // +1 or -1
  int hip_qpos, hip_qvel, hip_actuator;
};

const std::array<LegGeometry, 4>& legs() {
  static const std::array<LegGeometry, 4> g = [] {
    std::array<LegGeometry, 4> out{};
    for (int k = 0; k < 4; ++k) {
      const double angle = (45.0 + 90.0 * k) * kPi / 180.0;
      const int n = k + 1;
      out[k] = {-std::sin(angle), std::cos(angle),           (n % 2 == 1) ? 1.0 : -1.0,
                (n == 1 || n == 4) ? 1.0 : -1.0, 7 + 2 * k, 6 + 2 * k, 2 * (n % 4)};
    }
    return out;
  }();
  return g;
}

double torque(const AntGaitConfig& c, double target, double q, double qdot) {
  return std::clamp(c.p_gain * (target - q) - c.d_gain * qdot, -AntMaze::kActionScale, AntMaze::kActionScale);
}

}  // namespace

void AntGait::act(const double* obs, const std::array<double, 2>& direction, double action[8]) const {
  const AntGaitConfig& c = config_;
  // The walking direction in the torso's frame: R^T d for the torso quaternion (w, x, y, z).
  const double w = obs[3], x = obs[4], y = obs[5], z = obs[6];
  const double r00 = 1 - 2 * (y * y + z * z), r10 = 2 * (x * y + w * z);
  const double r01 = 2 * (x * y - w * z), r11 = 1 - 2 * (x * x + z * z);
  double bx = r00 * direction[0] + r10 * direction[1];
  double by = r01 * direction[0] + r11 * direction[1];
  const double norm = std::hypot(bx, by);
  const bool stand = norm < 1e-9 || !std::isfinite(norm);
  if (!stand) {
    bx /= norm;
    by /= norm;
  }
  // The gait's phase, read from the hips: projected on the pattern each leg would follow, the hip
  // angles give A cos(phase) and their velocities -A omega sin(phase).
  const double omega = 2 * kPi * c.frequency;
  double along = 0, rate = 0, weight = 0;
  double leg_weight[4];
  for (int k = 0; k < 4; ++k) {
    const LegGeometry& g = legs()[k];
    leg_weight[k] = stand ? 0.0 : g.tangent_x * bx + g.tangent_y * by;
    along += g.pair * leg_weight[k] * obs[g.hip_qpos];
    rate += g.pair * leg_weight[k] * obs[15 + g.hip_qvel];
    weight += leg_weight[k] * leg_weight[k];
  }
  double phase = 0;
  if (weight > 1e-9) phase = std::atan2(-rate / (omega * weight), along / weight);
  const double target_phase = phase + c.phase_lead;
  // The same swing on every hip yaws the torso; it is orthogonal to the walking pattern (the legs'
  // tangents sum to zero), so the phase reading above does not see it.
  double turn = 0;
  if (!stand && c.turn_gain != 0) {
    const double quarter = kPi / 2, heading = std::atan2(by, bx);
    turn = c.turn_gain * (heading - quarter * std::round(heading / quarter));
  }
  for (int k = 0; k < 4; ++k) {
    const LegGeometry& g = legs()[k];
    const double q = obs[g.hip_qpos], qdot = obs[15 + g.hip_qvel];
    const double hip_target = std::clamp((c.hip_amplitude * leg_weight[k] + turn) * g.pair * std::cos(target_phase),
                                         -kHipLimit, kHipLimit);
    // Stance while the foot sweeps backward along the walking direction: pair * sin(phase) > 0.
    const double stance = stand ? 1.0 : (g.pair * std::sin(target_phase) > 0 ? 1.0 : 0.0);
    const double ankle_target =
        g.ankle_sign * std::clamp(stance * c.ankle_stance + (1 - stance) * c.ankle_swing, kAnkleLow, kAnkleHigh);
    const double aq = obs[g.hip_qpos + 1], aqdot = obs[15 + g.hip_qvel + 1];
    action[g.hip_actuator] = torque(c, hip_target, q, qdot) / AntMaze::kActionScale;
    action[g.hip_actuator + 1] = torque(c, ankle_target, aq, aqdot) / AntMaze::kActionScale;
  }
}

AntNavigator::AntNavigator(const MazeLayout& layout, const AntNavigatorConfig& config)
    : layout_(layout), config_(config), routes_(layout), gait_(config.gait) {}

std::array<double, 2> AntNavigator::waypoint(const std::array<double, 2>& position,
                                             const std::array<double, 2>& goal) const {
  const MazeCell at = AntMazeGrid::cell_of(position[0], position[1]);
  const MazeCell end = AntMazeGrid::cell_of(goal[0], goal[1]);
  if (at == end || !layout_.is_free(at) || !layout_.is_free(end)) return goal;
  const MazeCell next = routes_.next(at, end);
  if (next == at) return goal;
  // Walk on to the next cell once lined up with it (near the line from this cell's centre to the
  // next's, and not behind this centre by more than the radius); otherwise to this cell's centre
  // first, which keeps the ant off the walls' corners.
  const auto centre = AntMazeGrid::centre(at);
  const auto following = AntMazeGrid::centre(next);
  const double ux = (following[0] - centre[0]) / AntMazeGrid::kScale;
  const double uy = (following[1] - centre[1]) / AntMazeGrid::kScale;
  const double ox = position[0] - centre[0], oy = position[1] - centre[1];
  const double along = ox * ux + oy * uy, lateral = std::abs(ox * uy - oy * ux);
  if (lateral > config_.reach_radius || along < -config_.reach_radius) return centre;
  return next == end ? goal : following;
}

void AntNavigator::act(const double* observation, const std::array<double, 2>& goal, double action[8]) const {
  const std::array<double, 2> position{observation[0], observation[1]};
  if (std::hypot(goal[0] - position[0], goal[1] - position[1]) <= config_.stand_radius) {
    gait_.act(observation, {0.0, 0.0}, action);
    return;
  }
  const auto to = waypoint(position, goal);
  gait_.act(observation, {to[0] - position[0], to[1] - position[1]}, action);
}

AntNavigatorTrialSummary run_ant_navigator_trials(const MazeLayout& layout, const AntNavigatorTrialConfig& config,
                                                  Progress* progress) {
  if (config.pairs <= 0) throw Error("pairs must be positive, got " + std::to_string(config.pairs));
  if (config.max_steps <= 0) throw Error("max steps must be positive, got " + std::to_string(config.max_steps));
  if (layout.free_cells().size() < 2) throw Error("maze '" + layout.name() + "' needs at least two free cells");
  const auto start_time = std::chrono::steady_clock::now();
  const auto model = std::make_shared<AntMazeModel>(layout);
  const AntNavigator navigator(layout, config.navigator);
  const MazeRoutes routes(layout);
  AntNavigatorTrialSummary summary;
  summary.trials.resize(static_cast<size_t>(config.pairs));
  std::atomic<int> next{0};
  std::mutex progress_mutex;
  int finished = 0;
  auto work = [&]() {
    AntMaze env(model);
    double obs[AntMaze::kQpos + AntMaze::kQvel], action[AntMaze::kActions];
    for (int p = next++; p < config.pairs; p = next++) {
      Rng rng(derive_seed(config.seed, static_cast<uint64_t>(p)));
      env.reset_in_random_cell(rng);
      const auto& cells = layout.free_cells();
      const MazeCell start_cell = AntMazeGrid::cell_of(env.position()[0], env.position()[1]);
      MazeCell goal_cell = start_cell;
      while (goal_cell == start_cell) goal_cell = cells[rng.below(cells.size())];
      const auto centre = AntMazeGrid::centre(goal_cell);
      const std::array<double, 2> goal{centre[0] + rng.uniform(0.0, 1.0), centre[1] + rng.uniform(0.0, 1.0)};
      env.set_target(goal[0], goal[1]);
      AntNavigatorTrial& trial = summary.trials[static_cast<size_t>(p)];
      trial.start = env.position();
      trial.goal = goal;
      trial.route_cells = routes.distance(start_cell, goal_cell);
      auto last = trial.start;
      int t = 0;
      for (; t < config.max_steps && !env.success(); ++t) {
        env.observation(obs);
        navigator.act(obs, goal, action);
        if (config.action_noise > 0)
          for (double& a : action) a = std::clamp(a + config.action_noise * rng.normal(), -1.0, 1.0);
        env.step(action);
        trial.fell = trial.fell || env.fallen();
        if ((t + 1) % 10 == 0) {
          const auto at = env.position();
          trial.distance += std::hypot(at[0] - last[0], at[1] - last[1]);
          last = at;
        }
      }
      const auto at = env.position();
      trial.distance += std::hypot(at[0] - last[0], at[1] - last[1]);
      trial.steps = t;
      trial.success = env.success();
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress->tick(++finished);
      }
    }
  };
  const int workers = std::max(1, std::min(config.workers, config.pairs));
  std::vector<std::thread> threads;
  for (int w = 1; w < workers; ++w) threads.emplace_back(work);
  work();
  for (auto& th : threads) th.join();

  int successes = 0, falls = 0;
  double steps = 0, distance = 0;
  for (const auto& t : summary.trials) {
    falls += t.fell;
    if (!t.success) continue;
    ++successes;
    steps += t.steps;
    distance += t.distance;
  }
  summary.success_rate = static_cast<double>(successes) / config.pairs;
  summary.fall_rate = static_cast<double>(falls) / config.pairs;
  summary.mean_steps_success = successes ? steps / successes : 0.0;
  summary.mean_speed = steps > 0 ? distance / (steps * AntMaze::kStepSeconds) : 0.0;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return summary;
}

std::string AntNavigatorTrialSummary::json() const {
  nlohmann::json j;
  j["pairs"] = trials.size();
  j["success_rate"] = success_rate;
  j["fall_rate"] = fall_rate;
  j["mean_steps_success"] = mean_steps_success;
  j["mean_speed_m_per_s"] = mean_speed;
  j["seconds"] = seconds;
  auto& list = j["trials"] = nlohmann::json::array();
  for (const auto& t : trials)
    list.push_back({{"start", t.start},
                    {"goal", t.goal},
                    {"route_cells", t.route_cells},
                    {"steps", t.steps},
                    {"success", t.success},
                    {"fell", t.fell},
                    {"distance", t.distance}});
  return j.dump(2) + "\n";
}

}  // namespace fist
