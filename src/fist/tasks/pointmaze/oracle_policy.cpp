#include "fist/tasks/pointmaze/oracle_policy.h"

#include "fist/common/error.h"

namespace fist {

OraclePolicy::OraclePolicy(const MazeLayout& layout, std::array<double, 2> target, int64_t max_batch,
                           const WaypointControllerConfig& config)
    : target_(target) {
  if (max_batch < 1) throw Error("oracle policy: max batch must be at least 1");
  controllers_.assign(static_cast<size_t>(max_batch), WaypointController(layout, config));
  rngs_.resize(static_cast<size_t>(max_batch));
}

void OraclePolicy::reset(int64_t slot, uint64_t seed) {
  controllers_.at(static_cast<size_t>(slot)).clear();
  rngs_.at(static_cast<size_t>(slot)).seed_with(seed);
}

void OraclePolicy::act_batch(int64_t n, const double* obs, double* actions) {
  if (n > max_batch()) throw Error("oracle policy: batch of " + std::to_string(n) + " exceeds its slots");
  for (int64_t b = 0; b < n; ++b) {
    const double* o = obs + 4 * b;
    controllers_[static_cast<size_t>(b)].act({o[0], o[1]}, {o[2], o[3]}, target_, rngs_[static_cast<size_t>(b)],
                                             actions + 2 * b);
  }
}

}  // namespace fist
