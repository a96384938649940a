#pragma once
// What the evaluation runner drives: a policy serving up to max_batch() environments at once, one
// slot each. FIST, and later the baselines, implement it; plain arrays in and out, no torch.
#include <cstdint>

namespace fist {

class BatchPolicy {
 public:
  virtual ~BatchPolicy() = default;
  virtual int64_t max_batch() const = 0;
  // The observation it reads and the action it writes, per slot: the evaluation checks them
  // against the environment's before the first step, since act_batch trusts the caller's arrays.
  virtual int64_t observation_size() const = 0;
  virtual int64_t action_size() const = 0;
  // Starts a new episode in `slot`, reseeding whatever the policy samples.
  virtual void reset(int64_t slot, uint64_t seed) = 0;
  // One control step for slots 0..n-1: observations [n, S] -> actions [n, A].
  virtual void act_batch(int64_t n, const double* observations, double* actions) = 0;
};

}  // namespace fist
