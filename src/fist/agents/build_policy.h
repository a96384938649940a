#pragma once
// Builds the skill policy a PolicySpec describes: FIST, SPiRL and their ablations, and FIST from
// anywhere with its plan. The one place every skill policy is assembled, for the reproduction's
// methods and for `fist evaluate` alike.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "fist/agents/from_anywhere_policy.h"
#include "fist/agents/policy_spec.h"
#include "fist/data/dataset.h"
#include "fist/runtime/policy_bundle.h"

namespace fist {

struct PolicyInputs {
  const Dataset* demos = nullptr;      // the demos (all of them; the spec's first_demos picks)
  const Dataset* plan_data = nullptr;  // the plan's data when already read (else read from spec.plan->data)
  int64_t max_batch = 1;               // environments served at once
  uint64_t seed = 0;                   // the plan graph's node draws and calibration pairs (the run's seed)
  // Called with what a file is ("skills", "plan.skills", "plan.data") and its observation and action
  // sizes before the policy is built, to check them against the environment; may be null.
  std::function<void(const std::string& what, int64_t observation_size, int64_t action_size)> check_sizes;
  // How a spec key is named in errors ("--skills" on the command line, "policy.json: skills" from a file).
  std::function<std::string(const std::string& key)> name_of = [](const std::string& key) { return key; };
};

struct BuiltPolicy {
  std::unique_ptr<BatchPolicy> policy;
  FromAnywherePolicy* anywhere = nullptr;  // the policy, when the spec has a plan
  PolicySpec spec;                         // as built: the horizon resolved to the skill model's
};

BuiltPolicy build_policy(const PolicySpec& spec, const PolicyInputs& inputs);

// The policy bundle (runtime/policy_bundle.h) of a spec without a plan: its networks, the demos it
// pools and its settings, with the spec, the code version and the source files' paths and
// fingerprints as provenance. Write it with write_policy_bundle.
PolicyBundle policy_bundle(const PolicySpec& spec, const PolicyInputs& inputs);

}  // namespace fist
