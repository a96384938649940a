#pragma once
// The physics of a task, as the generic rollout drives it (in the style of MuJoCo MPC's task
// interface): sizes, reset to a given start, step, observation, and the full simulator state.
// Plain arrays in and out, no allocation per step, so a policy can run inside a control loop.
// What counts as success, reward or a finished episode is the task's episode scorer, not this.
#include <cstdint>
#include <vector>

namespace fist {

class Environment {
 public:
  virtual ~Environment() = default;

  virtual int observation_size() const = 0;  // PointMaze 4, AntMaze 29, Kitchen 60
  virtual int action_size() const = 0;
  // The range step() clips each action value to: low[k] <= action[k] <= high[k] (action_size() each).
  virtual void action_range(double* low, double* high) const = 0;
  // The length of a start state (the task's own layout, e.g. PointMaze (x, y, vx, vy)).
  virtual int start_size() const = 0;

  // Seeds the environment's own randomness (e.g. observation noise) for the episode that the next
  // reset_to begins, so that an episode does not depend on which episodes ran before it in the
  // same environment. Deterministic environments ignore it.
  virtual void seed_episode(uint64_t /*seed*/) {}
  // Puts the system in `start` (start_size() values), at rest otherwise.
  virtual void reset_to(const double* start) = 0;
  // Applies `action` (action_size() values; clipped to the valid range) for one control step.
  virtual void step(const double* action) = 0;
  // Writes the current observation (observation_size() values).
  virtual void observation(double* out) const = 0;

  // Simulated seconds one step() advances (its physics steps times their timestep).
  virtual double step_seconds() const = 0;

  // The current state drawn from the task's own camera, as RGB rows top-down ([height][width][3]
  // bytes into `rgb`; MuJoCo's renderer, offscreen). False where the environment cannot draw itself.
  virtual bool render(int /*width*/, int /*height*/, uint8_t* /*rgb*/) { return false; }

  // The complete simulator state, enough to continue exactly from here.
  virtual std::vector<double> state() const = 0;
  virtual void set_state(const std::vector<double>& state) = 0;

  std::vector<double> observation() const {
    std::vector<double> obs(static_cast<size_t>(observation_size()));
    observation(obs.data());
    return obs;
  }
};

}  // namespace fist
