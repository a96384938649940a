#pragma once
// The atomic-action baselines as policies: BC+FT acts with pi(a | s_t); Goal-BC with
// q(a | s_t, target), the target found by FIST's demo look-up (demo_lookup.h). Each acts with the
// Gaussian's mean, or samples from it as the authors' code does (ActionAgentOptions::sample).
// Plain float networks (dense_network.h); nothing is allocated per step.
#include <cstdint>
#include <memory>
#include <vector>

#include "fist/runtime/batch_policy.h"
#include "fist/runtime/demo_lookup.h"
#include "fist/runtime/dense_network.h"
#include "fist/common/rng.h"

namespace fist {

struct ActionAgentOptions {
  bool sample = true;  // a ~ N(mu, sigma^2) as the authors' code; false: act with the mean
  // The policy's clamp of log sigma (its ActionPolicyConfig), applied before sampling.
  float log_sigma_min = -10.f, log_sigma_max = 2.f;
};

class ActionAgent final : public BatchPolicy {
 public:
  // `policy` maps s (or cat(s, target) when `lookup` is given) to (mu, log sigma) of the action.
  ActionAgent(DenseNetwork policy, int64_t state_dim, int64_t action_dim, std::unique_ptr<DemoLookup> lookup,
              int64_t max_batch, ActionAgentOptions options = {});
  int64_t max_batch() const override { return max_batch_; }
  int64_t observation_size() const override { return state_dim_; }
  int64_t action_size() const override { return action_dim_; }
  void reset(int64_t slot, uint64_t seed) override;
  void act_batch(int64_t n, const double* observations, double* actions) override;

 private:
  DenseNetwork policy_;
  int64_t state_dim_, action_dim_, max_batch_;
  std::unique_ptr<DemoLookup> lookup_;
  ActionAgentOptions options_;
  std::vector<Rng> rngs_;  // per slot, reseeded at reset
  std::vector<float> obs_f_, in_, out_, scratch_;
  std::vector<int64_t> nearest_;
};

}  // namespace fist
