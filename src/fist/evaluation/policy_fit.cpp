#include "fist/evaluation/policy_fit.h"

#include "fist/common/error.h"

namespace fist {

void check_sizes_fit(const std::string& what, int64_t observation_size, int64_t action_size, const Environment& env,
                     const std::string& environment) {
  const int64_t S = env.observation_size(), A = env.action_size();
  const bool actions_checked = action_size >= 0;
  if (observation_size == S && (!actions_checked || action_size == A)) return;
  const auto sizes = [&](int64_t s, int64_t a) {
    return "observations of " + std::to_string(s) + " values" +
           (actions_checked ? " and actions of " + std::to_string(a) : std::string());
  };
  throw Error(what + " does not fit " + environment + ": it has " + sizes(observation_size, action_size) + ", " +
              environment + " has " + sizes(S, A) + " (made for another task?)");
}

}  // namespace fist
