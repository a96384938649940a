// The public runtime API (include/fist/runtime.h) over the policy bundle and FistPolicy.
#include "fist/runtime.h"

#include <cmath>
#include <map>

#include "fist/runtime/fist_policy.h"
#include "fist/runtime/policy_bundle.h"

namespace fist {

struct Policy::Impl {
  std::string path;
  std::unique_ptr<FistPolicy> policy;
  std::map<std::string, std::string> metadata;
};

Policy::Policy(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Policy::Policy(Policy&&) noexcept = default;
Policy& Policy::operator=(Policy&&) noexcept = default;
Policy::~Policy() = default;

int64_t Policy::observation_size() const { return impl_->policy->observation_size(); }
int64_t Policy::action_size() const { return impl_->policy->action_size(); }
int64_t Policy::max_batch() const { return impl_->policy->max_batch(); }
int64_t Policy::horizon() const { return impl_->policy->options().horizon; }
int64_t Policy::demo_states() const { return impl_->policy->lookup() ? impl_->policy->demo_state_count() : 0; }
const std::string& Policy::path() const { return impl_->path; }

std::string Policy::metadata(const std::string& key) const {
  const auto it = impl_->metadata.find(key);
  return it == impl_->metadata.end() ? std::string() : it->second;
}

void Policy::reset(uint64_t seed, int64_t slot) {
  if (slot < 0 || slot >= max_batch())
    throw Error(impl_->path + ": reset: slot " + std::to_string(slot) + " outside 0.." + std::to_string(max_batch() - 1));
  impl_->policy->reset(slot, seed);
}

void Policy::act(const double* observation, int64_t observation_count, double* action, int64_t action_count) {
  act_batch(1, observation, observation_count, action, action_count);
}

void Policy::act_batch(int64_t n, const double* observations, int64_t observations_count, double* actions,
                       int64_t actions_count) {
  const int64_t S = observation_size(), A = action_size();
  if (n < 1 || n > max_batch())
    throw Error(impl_->path + ": act: " + std::to_string(n) + " observations, the policy serves 1.." +
                std::to_string(max_batch()) + " (load_policy's max_batch)");
  if (observations_count != n * S)
    throw Error(impl_->path + ": act: " + std::to_string(observations_count) + " observation values, expected " +
                std::to_string(n) + " x " + std::to_string(S) + " (the policy's observation size)");
  if (actions_count != n * A)
    throw Error(impl_->path + ": act: room for " + std::to_string(actions_count) + " action values, expected " +
                std::to_string(n) + " x " + std::to_string(A) + " (the policy's action size)");
  if (!observations || !actions) throw Error(impl_->path + ": act: null observation or action array");
  for (int64_t i = 0; i < n * S; ++i)
    if (!std::isfinite(observations[i]))
      throw Error(impl_->path + ": act: observation value " + std::to_string(observations[i]) + " at " +
                  (n > 1 ? "row " + std::to_string(i / S) + ", " : std::string()) + "index " +
                  std::to_string(i % S) + " is not finite");
  impl_->policy->act_batch(n, observations, actions);
}

Policy load_policy(const std::string& path, int64_t max_batch) {
  if (max_batch < 1) throw Error(path + ": load_policy: max_batch must be at least 1, got " + std::to_string(max_batch));
  auto impl = std::make_unique<Policy::Impl>();
  impl->path = path;
  impl->policy = load_bundle_policy(path, max_batch, &impl->metadata);
  return Policy(std::move(impl));
}

const char* runtime_version() { return FIST_RELEASE_VERSION; }

}  // namespace fist
