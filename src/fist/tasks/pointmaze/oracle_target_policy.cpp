#include "fist/tasks/pointmaze/oracle_target_policy.h"

namespace fist {

OracleTargetPolicy::OracleTargetPolicy(std::unique_ptr<FistPolicy> skills, const MazeLayout& layout, std::array<double, 2> target,
                                       int horizon)
    : skills_(std::move(skills)), oracle_(layout), target_{target[0], target[1]}, horizon_(horizon),
      targets_(static_cast<size_t>(skills_->max_batch() * 4)) {}

void OracleTargetPolicy::act_batch(int64_t n, const double* observations, double* actions) {
  for (int64_t i = 0; i < n; ++i) oracle_.predict(observations + i * 4, target_, horizon_, targets_.data() + i * 4);
  skills_->act_batch_with_targets(n, observations, targets_.data(), actions);
}

}  // namespace fist
