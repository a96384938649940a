#pragma once
// A trained skill policy in one file (docs/cpp.md, The policy bundle): the control loop's
// networks (float32, BatchNorm folded), every demo state pooled with the demos' lengths and their
// look-up embeddings, and in the safetensors header's __metadata__ every setting the policy needs.
// `fist export policy` writes one; fist::load_policy (fist/runtime.h) and fist.Policy.load run it.
// Reading one needs no torch: the file is plain tensors, and nothing in it is executed.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fist/runtime/demo_states.h"
#include "fist/runtime/fist_policy.h"

namespace fist {

constexpr const char* kPolicyBundleFormat = "fist-policy";
constexpr int kPolicyBundleVersion = 1;

struct PolicyBundle {
  FistNetworks networks;
  DemoStates demos;           // empty for SkillSource::StatePrior
  FistPolicyOptions options;  // horizon (resolved), look-up, z source and sampling, re-selection, half weights
  // Recorded, not read back into the policy: the PolicySpec it was exported from (JSON), the code
  // version that wrote it and the source files' fingerprints (JSON), under those keys.
  std::map<std::string, std::string> provenance;
  // As read: the demos' look-up embeddings the file stores ([P, E]; learned look-up only).
  std::vector<float> embeddings;
};

// Writes `bundle` atomically; the demos' embeddings are computed here with the bundle's distance
// encoder. Throws fist::Error naming `path` when the bundle cannot become a working policy.
void write_policy_bundle(const std::string& path, const PolicyBundle& bundle);
// Reads and checks a bundle: format and version, every setting, every tensor's shape against the
// settings, and the stored embeddings against the distance encoder's. Errors name the file.
PolicyBundle read_policy_bundle(const std::string& path, std::map<std::string, std::string>* metadata = nullptr);
// The policy a bundle runs, serving up to `max_batch` environments; with `metadata`, the header's
// __metadata__ too.
std::unique_ptr<FistPolicy> load_bundle_policy(const std::string& path, int64_t max_batch = 1,
                                               std::map<std::string, std::string>* metadata = nullptr);

// "none" / "relu" / "leaky_relu"
const char* activation_name(Activation activation);

}  // namespace fist
