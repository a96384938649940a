#pragma once
// The small interface every environment implements (PointMaze now; the ant and the kitchen
// later), in the style of MuJoCo MPC's task interface: plain arrays in and out, no allocation
// per step, so a policy can run inside a control loop.
#include <cstdint>
#include <string>
#include <vector>

namespace fist {

class Environment {
 public:
  virtual ~Environment() = default;

  virtual std::string name() const = 0;
  virtual int observation_size() const = 0;  // PointMaze 4, AntMaze 29, Kitchen 60
  virtual int action_size() const = 0;

  // Seeds the environment's own random stream, then resets to a random start state.
  virtual void reset(uint64_t seed) = 0;
  // Applies `action` (action_size() values; clipped to the valid range) for one control step and
  // returns the reward.
  virtual double step(const double* action) = 0;
  // Writes the current observation (observation_size() values).
  virtual void observation(double* out) const = 0;
  // Whether the task is accomplished in the current state.
  virtual bool success() const = 0;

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
