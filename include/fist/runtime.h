#pragma once
// fist's policy runtime: runs a trained FIST (or SPiRL) skill policy from one policy bundle file
// (`fist export policy ... --out policy.safetensors`) inside a control loop. It links no libtorch,
// MuJoCo or HDF5: the C++17 standard library only. docs/cpp.md has the API, the bundle format,
// threading and real-time notes.
//
//   fist::Policy policy = fist::load_policy("policy.safetensors");
//   policy.reset(seed);                                   // at each episode's start
//   policy.act(observation, policy.observation_size(),    // every control step
//              action, policy.action_size());
//
// Memory is allocated by load_policy; reset and act allocate nothing. A Policy is not thread-safe:
// use one instance per thread (or per robot). Every error is a fist::Error (a std::runtime_error)
// whose message names the file or the sizes at fault.
#include <cstdint>
#include <memory>
#include <string>

#include "fist/common/error.h"

namespace fist {

class FistPolicy;

class Policy {
 public:
  Policy(Policy&&) noexcept;
  Policy& operator=(Policy&&) noexcept;
  ~Policy();

  // Sizes of one observation and one action (doubles), and how many environments act_batch serves.
  int64_t observation_size() const;
  int64_t action_size() const;
  int64_t max_batch() const;
  // H, the look-ahead along the demos; how many demo states the look-up holds.
  int64_t horizon() const;
  int64_t demo_states() const;
  // The bundle's file, and a value of its header's __metadata__ ("" when absent): "policy" (the
  // settings, JSON), "spec" (the PolicySpec it was exported from, JSON), "code_version", "sources".
  const std::string& path() const;
  std::string metadata(const std::string& key) const;

  // Starts an episode in `slot` (0 .. max_batch-1): the skill is re-selected at the next step and
  // the sampling of z reseeded (the same seed gives the same actions).
  void reset(uint64_t seed, int64_t slot = 0);
  // One control step of slot 0: observation [observation_size] -> action [action_size]. Throws
  // fist::Error when a size differs from the bundle's or an observation value is not finite (the
  // networks would turn it into an action a robot must never be sent).
  void act(const double* observation, int64_t observation_count, double* action, int64_t action_count);
  // One step of slots 0..n-1: observations [n, observation_size] -> actions [n, action_size], the
  // networks batched across the slots. The counts are the arrays' lengths in doubles.
  void act_batch(int64_t n, const double* observations, int64_t observations_count, double* actions,
                 int64_t actions_count);

 private:
  struct Impl;
  explicit Policy(std::unique_ptr<Impl> impl);
  friend Policy load_policy(const std::string& path, int64_t max_batch);
  std::unique_ptr<Impl> impl_;
};

// Reads and checks a policy bundle (format, version, every setting and tensor size), and builds its
// policy for up to `max_batch` environments at once.
Policy load_policy(const std::string& path, int64_t max_batch = 1);

// The release of the library ("0.1.0").
const char* runtime_version();

}  // namespace fist
