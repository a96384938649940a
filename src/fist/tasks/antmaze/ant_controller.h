#pragma once
// A goal-reaching controller for the AntMaze ant, designed here (no learned weights): a trot
// steered toward grid waypoints. Its action is a function of the observation and the goal only:
// the gait's phase is read from the hip angles and velocities, not kept in a clock, so skill
// models that see the observation can see everything that decides the action (docs/design.md,
// AntMaze).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fist/envs/maze_layout.h"

namespace fist {

struct AntGaitConfig {
  // The swing's amplitude exceeds the hips' +-30 degrees, so their targets are a flattened cosine:
  // with the lead and frequency below, 1.4x the speed of a 0.5 rad swing, still without falls
  // (docs/design.md, AntMaze controller).
  double hip_amplitude = 1.0;      // rad, of the hip swing along the walking direction
  double frequency = 0.35;         // Hz: scales the hip velocities when the phase is read
  double phase_lead = 1.4;         // rad: hips are driven toward the phase this far ahead
  double ankle_stance = 0.9;       // rad magnitude of the ankle in stance (foot pressed down)
  double ankle_swing = 0.52;       // rad magnitude of the ankle in swing (foot lifted)
  // rad of hip swing, in phase with the walk, per rad that the walking direction lies off the
  // torso's nearest axis (between two legs, where all four push; along a leg's diagonal only two
  // do): turns the torso toward it. 0 walks without turning (data version 2).
  double turn_gain = 0.5;
  double p_gain = 40.0;            // torque = clip(p (target - q) - d qdot, +-30)
  double d_gain = 4.0;
};

// The trot: walks in a world-frame direction, whatever the torso's heading.
class AntGait {
 public:
  explicit AntGait(const AntGaitConfig& config = {}) : config_(config) {}
  // `observation` is the ant's 29 values; `direction` a world-frame (x, y) vector (any length;
  // zero stands). Writes 8 actions in [-1, 1], in the actuator order.
  void act(const double* observation, const std::array<double, 2>& direction, double action[8]) const;
  const AntGaitConfig& config() const { return config_; }

 private:
  AntGaitConfig config_;
};

struct AntNavigatorConfig {
  AntGaitConfig gait;
  // A waypoint (a cell's centre on the route) counts as reached within this distance, and the
  // next cell's centre becomes the waypoint.
  double reach_radius = 1.5;
  // Within this distance of the goal the ant stands still instead of stepping around it.
  double stand_radius = 0.25;
};

// Routes over the maze's grid (shortest path) and walks the trot from cell centre to cell centre,
// then to the exact goal in its cell.
class AntNavigator {
 public:
  explicit AntNavigator(const MazeLayout& layout, const AntNavigatorConfig& config = {});
  // The world (x, y) the ant should walk toward from `position` on the way to `goal`.
  std::array<double, 2> waypoint(const std::array<double, 2>& position, const std::array<double, 2>& goal) const;
  void act(const double* observation, const std::array<double, 2>& goal, double action[8]) const;
  const AntNavigatorConfig& config() const { return config_; }

 private:
  MazeLayout layout_;
  AntNavigatorConfig config_;
  MazeRoutes routes_;
  AntGait gait_;
};

// How well the navigator walks between random start-goal pairs of a maze: each pair starts at a
// random free cell (D4RL's reset noise) and walks to a random point of another random free cell.
struct AntNavigatorTrialConfig {
  int pairs = 200;
  uint64_t seed = 1;
  double action_noise = 0.0;  // N(0, sd^2) on every action element, then clipped
  int max_steps = 1000;
  int workers = 1;
  AntNavigatorConfig navigator;
};

struct AntNavigatorTrial {
  std::array<double, 2> start{}, goal{};
  int route_cells = 0;   // grid moves on the shortest route
  int steps = 0;         // to success, or max_steps
  bool success = false;
  bool fell = false;     // the torso ever dropped below AntMaze::kFallenHeight
  double distance = 0;   // metres walked (torso, sampled once a second)
};

struct AntNavigatorTrialSummary {
  std::vector<AntNavigatorTrial> trials;
  double success_rate = 0, fall_rate = 0;
  double mean_steps_success = 0;  // over the successful pairs
  double mean_speed = 0;          // m/s walked over the successful pairs' time
  double seconds = 0;             // wall time of the measurement
  std::string json() const;
};

class Progress;
// Pairs run on `workers` threads; each draws from its own seed stream, so results do not depend
// on the workers.
AntNavigatorTrialSummary run_ant_navigator_trials(const MazeLayout& layout, const AntNavigatorTrialConfig& config,
                                                  Progress* progress = nullptr);

}  // namespace fist
