#pragma once
// The flags that describe a skill policy (the keys of a PolicySpec, agents/policy_spec.h), shared by
// `fist evaluate` and `fist export policy`: given alone, or as overrides of a --policy file.
#include "fist/agents/policy_spec.h"
#include "fist/cli/args.h"

namespace fist::cli {

// --skills, --distance-model, --lookup, --lookup-dims, --z-from, --horizon, --reselect, --mean-z,
// --half-weights.
void add_policy_options(Args& args);
// FIST from anywhere's --plan-* options.
void add_plan_options(Args& args);

// `spec` with the policy flags applied: every one (a policy given by flags), or only those given
// on the command line (overrides of a --policy file). Checks each value as it is read, and a
// policy given by flags alone as a whole (check_policy_spec, its errors naming the flags; a
// UsageError). With `plan_flags`, the --plan-* options too (add_plan_options).
PolicySpec with_policy_flags(PolicySpec spec, const Args& args, bool only_given, bool plan_flags = true);

// The flag of a policy spec's key ("plan.dims" -> "--plan-dims"), for errors about a policy given
// by flags.
std::string flag_of(const std::string& key);

}  // namespace fist::cli
