#pragma once
// The waypoint controller (oracle) that made D4RL's maze2d data: plan a shortest route over the
// grid to the target's cell, follow noisy per-cell waypoints with a PD law, finish on the exact
// target (docs/design.md, PointMaze).
#include <array>
#include <memory>
#include <vector>

#include "fist/common/rng.h"
#include "fist/envs/maze_layout.h"

namespace fist {

class PointMaze;

struct WaypointControllerConfig {
  double p_gain = 10.0;
  double d_gain = -1.0;
  double solve_threshold = 0.1;  // advance / done radius
  double waypoint_noise = 0.2;   // each intermediate waypoint is its cell minus U(0, 1) * noise
  int max_plan_cells = 100;
};

class WaypointController {
 public:
  using Vec2 = std::array<double, 2>;

  explicit WaypointController(const MazeLayout& layout, const WaypointControllerConfig& config = {});

  // The PD action toward the current waypoint, clipped to [-1, 1]; replans when `target` differs
  // from the last one. Returns true once within solve_threshold of the target ("done").
  bool act(const Vec2& position, const Vec2& velocity, const Vec2& target, Rng& rng, double action[2]);
  // Plans a new route from `position` to `target` (drawing waypoint noise from `rng`).
  void replan(const Vec2& position, const Vec2& target, Rng& rng);
  // Forgets the plan: the next act() replans.
  void clear() { has_plan_ = false; }

  const std::vector<Vec2>& waypoints() const { return waypoints_; }
  size_t waypoint_index() const { return waypoint_index_; }
  // Number of grid moves on a shortest route between two free cells (-1 if unreachable).
  int grid_distance(const MazeCell& from, const MazeCell& to) const;
  const WaypointControllerConfig& config() const { return config_; }

 private:
  MazeLayout layout_;
  WaypointControllerConfig config_;
  MazeRoutes routes_;
  std::vector<Vec2> waypoints_;
  size_t waypoint_index_ = 0;
  Vec2 target_{0.0, 0.0};
  bool has_plan_ = false;
};

// Where the unnoised oracle would be `horizon` steps ahead of a given state: simulates the
// controller (without action noise, and by default without waypoint noise) on a private copy of
// the environment. The paper's FIST-oracle ablation conditions the inverse model on this.
class OracleLookahead {
 public:
  OracleLookahead(const MazeLayout& layout, WaypointControllerConfig config = no_noise());
  ~OracleLookahead();
  // `observation` is (x, y, vx, vy); writes the observation reached after `horizon` steps.
  void predict(const double* observation, const WaypointController::Vec2& target, int horizon, double* out);
  static WaypointControllerConfig no_noise() {
    WaypointControllerConfig c;
    c.waypoint_noise = 0.0;
    return c;
  }

 private:
  WaypointController controller_;
  std::unique_ptr<PointMaze> env_;
  Rng rng_{0};
};

}  // namespace fist
