#include "fist/tasks/pointmaze/waypoint_controller.h"

#include <algorithm>
#include <cmath>
#include <deque>

#include "fist/common/error.h"
#include "fist/tasks/pointmaze/point_maze.h"

namespace fist {
namespace {
// Move order when routes tie, as D4RL's grid actions: up, down, left, right in (row, col).
constexpr int kMoves[4][2] = {{0, -1}, {0, 1}, {-1, 0}, {1, 0}};
}  // namespace

WaypointController::WaypointController(const MazeLayout& layout, const WaypointControllerConfig& config)
    : layout_(layout), config_(config), cols_(layout.cols()), cells_(layout.rows() * layout.cols()) {
  // All-pairs grid distances by one breadth-first search per target: mazes are small.
  distance_.assign(static_cast<size_t>(cells_) * cells_, -1);
  std::deque<MazeCell> queue;
  for (const auto& t : layout_.free_cells()) {
    int* dist = distance_.data() + static_cast<size_t>(index(t)) * cells_;
    dist[index(t)] = 0;
    queue.assign(1, t);
    while (!queue.empty()) {
      const MazeCell c = queue.front();
      queue.pop_front();
      for (const auto& m : kMoves) {
        const MazeCell n{c.row + m[0], c.col + m[1]};
        if (layout_.is_free(n) && dist[index(n)] < 0) {
          dist[index(n)] = dist[index(c)] + 1;
          queue.push_back(n);
        }
      }
    }
  }
}

int WaypointController::grid_distance(const MazeCell& from, const MazeCell& to) const {
  if (!layout_.is_free(from) || !layout_.is_free(to)) return -1;
  return distance_[static_cast<size_t>(index(to)) * cells_ + index(from)];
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
  const int* dist = distance_.data() + static_cast<size_t>(index(goal)) * cells_;
  if (layout_.is_free(at) && dist[index(at)] >= 0) {
    for (int k = 0; k < config_.max_plan_cells && at != goal; ++k) {
      MazeCell next = at;
      for (const auto& m : kMoves) {
        const MazeCell n{at.row + m[0], at.col + m[1]};
        if (layout_.is_free(n) && dist[index(n)] == dist[index(at)] - 1) {
          next = n;
          break;
        }
      }
      at = next;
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
