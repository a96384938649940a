// fist_bench policy-bundle: a trained policy (a policy.json that fist reproduce or fist evaluate
// wrote) run two ways side by side in one process: built from its model files (TorchScript
// archives read with libtorch, the demos' HDF5), as fist evaluate builds it, and from its policy
// bundle through the torch-free runtime (fist::load_policy). Load time and file sizes of each, then
// control steps at batch 1 on the same observations (two runs of each, in turn): median and p99,
// and whether every action is the same to the bit.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "benchmarks.h"
#include "fist/agents/build_policy.h"
#include "fist/cli/args.h"
#include "fist/common/atomic_file.h"
#include "fist/common/build_info.h"
#include "fist/common/rng.h"
#include "fist/data/hdf5_io.h"
#include "fist/models/torch_setup.h"
#include "fist/runtime.h"
#include "fist/runtime/policy_bundle.h"

namespace fist::bench {
namespace {

using clock = std::chrono::steady_clock;

double micros_since(clock::time_point t0) { return std::chrono::duration<double, std::micro>(clock::now() - t0).count(); }

struct Percentiles {
  double median = 0, p99 = 0;
};

Percentiles percentiles(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  return {t[t.size() / 2], t[t.size() * 99 / 100]};
}

int64_t file_bytes(const std::string& path) { return path.empty() ? 0 : static_cast<int64_t>(std::filesystem::file_size(path)); }

}  // namespace

int policy_bundle_benchmark(const cli::Argv& argv) {
  cli::Args args("fist_bench policy-bundle --policy SPEC.json [--steps N] [--json FILE]",
                 "Times a trained policy built from its model files (libtorch, HDF5) and from its policy bundle "
                 "(the torch-free runtime) side by side: load time, file sizes, and control steps at batch 1 on "
                 "the same observations (median, p99), checking that every action is the same.");
  args.required("policy", "a policy spec (policy.json of fist reproduce's <method>/seed<k>/)")
      .option("steps", "20000", "timed steps of each")
      .option("bundle", "", "where to write the bundle (default: a temporary file)", "FILE")
      .option("json", "", "write results as JSON to this file");
  if (!args.parse(argv)) return 0;
  set_torch_threads(1);
  const PolicySpec spec = read_policy_spec(args.str("policy"));
  const std::string bundle =
      args.str("bundle").empty() ? (std::filesystem::temp_directory_path() / "fist_bench_policy.safetensors").string()
                                 : args.str("bundle");
  {
    const Dataset demos = read_dataset(spec.demos);
    PolicyInputs in;
    in.demos = &demos;
    write_policy_bundle(bundle, policy_bundle(spec, in));
  }
  // Load times, the best of five: each path from its files to a policy ready for its first step.
  double model_files_ms = 1e30, bundle_ms = 1e30;
  for (int k = 0; k < 5; ++k) {
    auto t0 = clock::now();
    const Dataset demos = read_dataset(spec.demos);
    PolicyInputs in;
    in.demos = &demos;
    const BuiltPolicy built = build_policy(spec, in);
    model_files_ms = std::min(model_files_ms, micros_since(t0) / 1000);
    t0 = clock::now();
    const Policy loaded = load_policy(bundle);
    bundle_ms = std::min(bundle_ms, micros_since(t0) / 1000);
  }
  const Dataset demos = read_dataset(spec.demos);
  PolicyInputs in;
  in.demos = &demos;
  BuiltPolicy built = build_policy(spec, in);
  BatchPolicy& from_models = *built.policy;
  Policy from_bundle = load_policy(bundle);
  const int64_t S = from_bundle.observation_size(), A = from_bundle.action_size();

  // Observations near the demos (a demo state plus noise of a tenth of each coordinate's spread),
  // as a policy meets them; the same sequence for both.
  const int64_t steps = args.integer("steps");
  std::vector<double> spread(static_cast<size_t>(S), 0.0);
  for (int64_t k = 0; k < S; ++k) {
    double lo = 1e300, hi = -1e300;
    for (int64_t t = 0; t < demos.size(); ++t) lo = std::min(lo, demos.observations.at(t, k)), hi = std::max(hi, demos.observations.at(t, k));
    spread[static_cast<size_t>(k)] = hi - lo;
  }
  Rng rng(0);
  std::vector<double> observations(static_cast<size_t>(steps * S));
  for (int64_t t = 0; t < steps; ++t) {
    const int64_t row = static_cast<int64_t>(rng.below(static_cast<uint64_t>(demos.size())));
    for (int64_t k = 0; k < S; ++k)
      observations[static_cast<size_t>(t * S + k)] = demos.observations.at(row, k) + 0.1 * spread[static_cast<size_t>(k)] * rng.normal();
  }
  std::vector<double> actions_models(static_cast<size_t>(steps * A)), actions_bundle(static_cast<size_t>(steps * A));
  std::vector<double> t_models(static_cast<size_t>(2 * steps)), t_bundle(static_cast<size_t>(2 * steps));
  // Each in a run of its own (the other's networks out of its caches, as in a robot's loop),
  // twice in turn, so that a drift of the machine's speed falls on both.
  for (int round = 0; round < 2; ++round) {
    from_models.reset(0, 1);
    for (int64_t t = 0; t < steps; ++t) {
      const auto t0 = clock::now();
      from_models.act_batch(1, observations.data() + t * S, actions_models.data() + t * A);
      t_models[static_cast<size_t>(round * steps + t)] = micros_since(t0);
    }
    from_bundle.reset(1);
    for (int64_t t = 0; t < steps; ++t) {
      const auto t0 = clock::now();
      from_bundle.act(observations.data() + t * S, S, actions_bundle.data() + t * A, A);
      t_bundle[static_cast<size_t>(round * steps + t)] = micros_since(t0);
    }
  }
  const bool same = std::memcmp(actions_models.data(), actions_bundle.data(), sizeof(double) * actions_models.size()) == 0;
  const Percentiles pm = percentiles(t_models), pb = percentiles(t_bundle);
  const int64_t model_bytes = file_bytes(spec.skills) + file_bytes(spec.distance_model) + file_bytes(spec.demos);
  std::printf("%s: observations of %lld, actions of %lld, %lld demo states\n", args.str("policy").c_str(),
              static_cast<long long>(S), static_cast<long long>(A), static_cast<long long>(from_bundle.demo_states()));
  std::printf("from the model files (libtorch, HDF5): %.1f ms to load %lld bytes; step median %.2f us, p99 %.2f us\n",
              model_files_ms, static_cast<long long>(model_bytes), pm.median, pm.p99);
  std::printf("from the policy bundle (fist::runtime): %.1f ms to load %lld bytes; step median %.2f us, p99 %.2f us\n",
              bundle_ms, static_cast<long long>(file_bytes(bundle)), pb.median, pb.p99);
  std::printf("%lld steps of each, twice; actions %s\n", static_cast<long long>(steps), same ? "the same to the bit" : "DIFFERENT");
  if (!args.str("json").empty()) {
    nlohmann::json j = {{"benchmark", "policy-bundle"}, {"policy", args.str("policy")}, {"code", build_info_json()},
                        {"observation_size", S}, {"action_size", A}, {"demo_states", from_bundle.demo_states()},
                        {"steps", steps}, {"same_actions", same},
                        {"model_files", {{"load_ms", model_files_ms}, {"bytes", model_bytes}, {"median_us", pm.median}, {"p99_us", pm.p99}}},
                        {"bundle", {{"load_ms", bundle_ms}, {"bytes", file_bytes(bundle)}, {"median_us", pb.median}, {"p99_us", pb.p99}}}};
    write_text_atomically(args.str("json"), j.dump(2) + "\n");
  }
  return same ? 0 : 1;
}

}  // namespace fist::bench
