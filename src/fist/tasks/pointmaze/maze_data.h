#pragma once
// Offline data and demonstrations for PointMaze, made by the noisy waypoint controller as D4RL's
// maze2d generator does (docs/design.md, PointMaze), in D4RL's flat dataset layout.
#include <cstdint>
#include <functional>

#include "fist/data/dataset.h"
#include "fist/envs/maze_layout.h"
#include "fist/tasks/pointmaze/waypoint_controller.h"

namespace fist {

class Progress;

// The generators' versions, part of every cached data stage's key: bump one when a change to the
// generator's code changes the data it writes, so stale files are not reused.
constexpr int kMazeDataGeneratorVersion = 1;
constexpr int kMazeDemoGeneratorVersion = 1;

struct MazeDataConfig {
  int64_t transitions = 4'000'000;
  uint64_t seed = 0;
  double action_noise = 0.5;      // N(0, noise^2) added to the controller's action, then clipped
  int max_episode_steps = 800;    // a new goal is drawn after this many steps (D4RL large)
  Precision precision = Precision::Float32;
  WaypointControllerConfig controller;
};

// One continuous rollout without resets on `layout`: the controller drives to a goal drawn
// uniformly among free cells (+ U(-0.1, 0.1)); when it is done or the episode cap is reached, a new
// goal is drawn and the rollout goes on from where it is. That row is marked a timeout, so
// episodes split where the goal changes. Unlike D4RL's script the state always advances (no jump).
// Keys: observations, actions, rewards (1 within 0.5 of the goal), terminals (all 0), timeouts,
// infos/goal, infos/qpos, infos/qvel.
Dataset generate_maze_data(const MazeLayout& layout, const MazeDataConfig& config, Progress* progress = nullptr);

struct MazeDemoConfig {
  int count = 10;
  uint64_t seed = 0;
  double action_noise = 0.5;
  int min_length = 100;         // demos shorter than this are discarded (they start too close)
  int max_episode_steps = 1000; // a demo that has not arrived by then is discarded
  int max_attempts = 100000;
  Precision precision = Precision::Float32;
  WaypointControllerConfig controller;
};

// `count` demonstrations on `layout` from random resets to `target_cell` (+ U(-0.1, 0.1)), with the
// same noisy controller; each ends on the row where the controller arrives (a terminal).
Dataset generate_maze_demos(const MazeLayout& layout, const MazeCell& target_cell, const MazeDemoConfig& config);

}  // namespace fist
