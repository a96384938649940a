// `fist export policy`: a trained skill policy as one policy bundle (runtime/policy_bundle.h), for
// the torch-free runtime (fist/runtime.h) and fist.Policy.load.
#include <cstdio>
#include <filesystem>

#include "fist/agents/build_policy.h"
#include "fist/cli/args.h"
#include "fist/cli/dataset_flags.h"
#include "fist/cli/commands.h"
#include "fist/cli/policy_flags.h"
#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/data/hdf5_io.h"
#include "fist/runtime/policy_bundle.h"

namespace fist::cli {
namespace {

int export_policy_command(const Argv& argv) {
  Args args("fist export policy (--skills MODEL | --policy SPEC.json) [--demos FILE] --out FILE [options]",
            "Writes a trained FIST (or SPiRL) policy as one policy bundle: the control loop's networks, the pooled "
            "demo states and their embeddings, and every setting, in the safetensors format. fist::load_policy "
            "(C++, no torch) and fist.Policy.load run it; docs/cpp.md describes the format.");
  args.required("out", "the bundle to write (policy.safetensors)")
      .option("policy", "", "a policy spec (JSON: policy.json of fist reproduce's <method>/seed<k>/ or of fist "
              "evaluate); the policy flags given beside it override its settings", "FILE")
      .option("demos", "", "the demonstrations (HDF5) the look-up pools (default: --policy's)", "FILE");
  add_policy_options(args);
  add_observation_keys_option(args);
  if (!args.parse(argv)) return 0;
  const std::string spec_source = args.str("policy");
  if (spec_source.empty() && args.str("skills").empty()) throw UsageError("give --skills MODEL or --policy SPEC.json");
  PolicySpec spec = with_policy_flags(spec_source.empty() ? PolicySpec{} : read_policy_spec(spec_source), args,
                                      !spec_source.empty(), /*plan_flags=*/false);
  check_policy_spec(spec, spec_source.empty() ? "the policy flags" : spec_source + " with the flags given");
  if (!args.str("demos").empty()) spec.demos = args.str("demos");
  if (spec.demos.empty()) throw UsageError("give --demos FILE (or a --policy that names its demos)");
  const std::string out = args.str("out");
  const std::filesystem::path parent = std::filesystem::path(out).parent_path();
  check_writable_directory(parent.empty() ? "." : parent.string(), "--out");
  const Dataset demos = read_dataset(spec.demos, read_options(args));
  PolicyInputs in;
  in.demos = &demos;
  in.name_of = [&](const std::string& key) { return spec_source.empty() ? flag_of(key) : spec_source + ": " + key; };
  in.check_sizes = [&](const std::string& what, int64_t observation_size, int64_t action_size) {
    if (observation_size != demos.observation_dim() || action_size != demos.action_dim())
      throw Error(what + " reads observations of " + std::to_string(observation_size) + " and writes actions of " +
                  std::to_string(action_size) + " values, the demos " + spec.demos + " hold " +
                  std::to_string(demos.observation_dim()) + " and " + std::to_string(demos.action_dim()) +
                  " (demos of another task?)");
  };
  write_policy_bundle(out, policy_bundle(spec, in));
  // Read back as a user's program will, so that a bundle that cannot run is never left behind.
  try {
    const auto policy = load_bundle_policy(out);
    std::printf("policy bundle written to %s (%lld bytes): observations of %lld, actions of %lld, %lld demo states, "
                "H = %lld\n",
                out.c_str(), static_cast<long long>(std::filesystem::file_size(out)),
                static_cast<long long>(policy->observation_size()), static_cast<long long>(policy->action_size()),
                static_cast<long long>(policy->lookup() ? policy->demo_state_count() : 0),
                static_cast<long long>(policy->options().horizon));
  } catch (const Error&) {
    std::filesystem::remove(out);
    throw;
  }
  return 0;
}

}  // namespace

int export_command(const Argv& argv) {
  return dispatch("fist export", {{"policy", "a trained policy as one bundle for the torch-free runtime",
                                   export_policy_command}},
                  argv);
}

}  // namespace fist::cli
