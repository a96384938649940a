#include "fist/tasks/pointmaze/waypoint_controller.h"

#include <algorithm>
#include <cmath>

#include "fist/common/error.h"
#include "fist/tasks/pointmaze/point_maze.h"

namespace fist {

WaypointController::WaypointController(const MazeLayout& layout, const WaypointControllerConfig& config)
    : layout_(layout), config_(config), routes_(layout) {}

int WaypointController::grid_distance(const MazeCell& from, const MazeCell& to) const {
  return routes_.distance(from, to);
}

void WaypointController::replan(const Vec2& position, const Vec2& target, Rng& rng) {
  const MazeCell goal = MazeLayout::cell_of(target[0], target[1]);
  MazeCell at = MazeLayout::cell_of(position[0], position[1]);
  waypoints_.clear();
  waypoint_index_ = 0;
  target_ = target;
  has_plan_ = true;
  if (!layout_.is_free(goal)) {
    // An unreachable target: hold still rather than drive into a wall.
    waypoints_.push_back(position);
    return;
  }
  if (routes_.distance(at, goal) >= 0) {
    for (int k = 0; k < config_.max_plan_cells && at != goal; ++k) {
      at = routes_.next(at, goal);
      if (at == goal) break;
      waypoints_.push_back({at.row - rng.uniform() * config_.waypoint_noise,
                            at.col - rng.uniform() * config_.waypoint_noise});
    }
  }
  waypoints_.push_back(target);
}

bool WaypointController::act(const Vec2& position, const Vec2& velocity, const Vec2& target, Rng& rng,
                             double action[2]) {
  if (!has_plan_ || target[0] != target_[0] || target[1] != target_[1]) replan(position, target, rng);
  const bool solved =
      std::hypot(position[0] - target_[0], position[1] - target_[1]) < config_.solve_threshold;
  const Vec2& goal = solved ? target_ : waypoints_[waypoint_index_];
  for (int k = 0; k < 2; ++k)
    action[k] = std::clamp(config_.p_gain * (goal[k] - position[k]) + config_.d_gain * velocity[k], -1.0, 1.0);
  if (!solved && waypoint_index_ + 1 < waypoints_.size() &&
      std::hypot(position[0] - goal[0], position[1] - goal[1]) < config_.solve_threshold)
    ++waypoint_index_;
  return solved;
}

OracleLookahead::OracleLookahead(const MazeLayout& layout, WaypointControllerConfig config)
    : controller_(layout, config), env_(std::make_unique<PointMaze>(layout)) {}

OracleLookahead::~OracleLookahead() = default;

void OracleLookahead::predict(const double* observation, const WaypointController::Vec2& target, int horizon,
                              double* out) {
  env_->reset_to(observation[0], observation[1], observation[2], observation[3]);
  controller_.clear();
  double action[2];
  for (int t = 0; t < horizon; ++t) {
    controller_.act(env_->position(), env_->velocity(), target, rng_, action);
    env_->step(action);
  }
  env_->observation(out);
}

}  // namespace fist
