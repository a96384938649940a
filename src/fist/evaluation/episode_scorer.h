#pragma once
// The per-episode side of a task's evaluation: it watches an episode step by step, says when the
// task is done, and gives the episode's metrics (PointMaze: length and success; the Kitchen:
// sub-tasks completed in order). One scorer per episode slot, reused episode after episode.
#include <functional>
#include <memory>

#include "fist/envs/environment.h"

namespace fist {

class EpisodeScorer {
 public:
  virtual ~EpisodeScorer() = default;
  // A new episode starts; `observation` is the environment's first one.
  virtual void begin(const Environment& env, const double* observation) = 0;
  // After step `step` (1, 2, ...) with the new observation; true ends the episode (task done).
  virtual bool after_step(const Environment& env, const double* observation, int step) = 0;
  // The episode's metrics, in the task's metric order, after `steps` steps of at most `max_steps`.
  virtual void finish(int steps, int max_steps, double* metrics) const = 0;
};

using EnvironmentFactory = std::function<std::unique_ptr<Environment>()>;
using ScorerFactory = std::function<std::unique_ptr<EpisodeScorer>()>;

}  // namespace fist
