#pragma once
// FIST's skills fed the inverse model's target by a function of the observation instead of the
// demo look-up: FIST (oracle), where a task's noiseless controller says where it will be H steps
// ahead (PointMaze's waypoint oracle, AntMaze's goal-reaching controller).
#include <functional>
#include <memory>
#include <vector>

#include "fist/runtime/batch_policy.h"
#include "fist/runtime/fist_policy.h"

namespace fist {

class TargetFedPolicy final : public BatchPolicy {
 public:
  // Writes the target state [S] for one observation [S].
  using TargetFunction = std::function<void(const double* observation, double* target)>;
  TargetFedPolicy(std::unique_ptr<FistPolicy> skills, TargetFunction target);
  int64_t max_batch() const override { return skills_->max_batch(); }
  int64_t observation_size() const override { return skills_->observation_size(); }
  int64_t action_size() const override { return skills_->action_size(); }
  void reset(int64_t slot, uint64_t seed) override { skills_->reset(slot, seed); }
  void act_batch(int64_t n, const double* observations, double* actions) override;

 private:
  std::unique_ptr<FistPolicy> skills_;
  TargetFunction target_;
  std::vector<double> targets_;  // [max_batch, S]
};

}  // namespace fist
