#pragma once
// The waypoint oracle as a policy: the D4RL controller without action noise driving each slot to a
// fixed target. It gives the scale of the evaluation tables ("how long the oracle takes").
#include <array>
#include <vector>

#include "fist/runtime/batch_policy.h"
#include "fist/tasks/pointmaze/waypoint_controller.h"

namespace fist {

class OraclePolicy final : public BatchPolicy {
 public:
  OraclePolicy(const MazeLayout& layout, std::array<double, 2> target, int64_t max_batch,
               const WaypointControllerConfig& config = {});
  int64_t max_batch() const override { return static_cast<int64_t>(controllers_.size()); }
  int64_t observation_size() const override { return 4; }  // (x, y, vx, vy)
  int64_t action_size() const override { return 2; }
  void reset(int64_t slot, uint64_t seed) override;
  void act_batch(int64_t n, const double* observations, double* actions) override;

 private:
  std::array<double, 2> target_;
  std::vector<WaypointController> controllers_;
  std::vector<Rng> rngs_;
};

}  // namespace fist
