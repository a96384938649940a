#pragma once
// A small, portable random number generator (xoshiro256**, seeded through splitmix64) with its
// own uniform and normal transforms, so that a seed gives the same numbers on every platform and
// standard library (std::normal_distribution is implementation-defined).
#include <cstdint>
#include <array>

namespace fist {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0) { seed_with(seed); }

  void seed_with(uint64_t seed);
  uint64_t next_u64();
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  double uniform(double low, double high) { return low + (high - low) * uniform(); }
  // Uniform integer in [0, n), unbiased.
  uint64_t below(uint64_t n);
  // Standard normal (Marsaglia polar method; pairs cached).
  double normal();
  double normal(double mean, double stddev) { return mean + stddev * normal(); }

  // Complete generator state, for checkpoints that must resume bit-exactly.
  struct State {
    std::array<uint64_t, 4> s;
    bool has_spare;
    double spare;
  };
  State state() const { return {s_, has_spare_, spare_}; }
  void set_state(const State& st) {
    s_ = st.s;
    has_spare_ = st.has_spare;
    spare_ = st.spare;
  }

 private:
  std::array<uint64_t, 4> s_{};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// Derives independent seeds for sub-streams (e.g. one per episode) from a base seed.
uint64_t derive_seed(uint64_t base, uint64_t stream);

}  // namespace fist
