#pragma once
// FIST with the oracle look-ahead (the paper's FIST (oracle) ablation, appendix): instead of the
// demo look-up, the target of the inverse skill model is where the noiseless waypoint controller
// would be H steps from the current state. Only for mazes, where that controller exists.
#include <array>
#include <memory>
#include <vector>

#include "fist/agents/batch_policy.h"
#include "fist/agents/fist_policy.h"
#include "fist/tasks/pointmaze/waypoint_controller.h"

namespace fist {

class OracleTargetPolicy final : public BatchPolicy {
 public:
  OracleTargetPolicy(std::unique_ptr<FistPolicy> skills, const MazeLayout& layout, std::array<double, 2> target, int horizon);
  int64_t max_batch() const override { return skills_->max_batch(); }
  void reset(int64_t slot, uint64_t seed) override { skills_->reset(slot, seed); }
  void act_batch(int64_t n, const double* observations, double* actions) override;

 private:
  std::unique_ptr<FistPolicy> skills_;
  OracleLookahead oracle_;
  WaypointController::Vec2 target_;
  int horizon_;
  std::vector<double> targets_;
};

}  // namespace fist
