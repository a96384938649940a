#include "fist/agents/target_fed_policy.h"

namespace fist {

TargetFedPolicy::TargetFedPolicy(std::unique_ptr<FistPolicy> skills, TargetFunction target)
    : skills_(std::move(skills)), target_(std::move(target)),
      targets_(static_cast<size_t>(skills_->max_batch() * skills_->state_dim())) {}

void TargetFedPolicy::act_batch(int64_t n, const double* observations, double* actions) {
  const int64_t S = skills_->state_dim();
  for (int64_t i = 0; i < n; ++i) target_(observations + i * S, targets_.data() + i * S);
  skills_->act_batch_with_targets(n, observations, targets_.data(), actions);
}

}  // namespace fist
