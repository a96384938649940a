#pragma once
// Process-wide libtorch settings: thread counts and seeding. Kept free of torch headers so that
// code which only configures torch does not pay for them.
#include <cstdint>

namespace fist {

// Intra-op and inter-op thread counts. On 2 busy cores, 1 thread is often faster: measure.
void set_torch_threads(int threads);
int torch_threads();
// Seeds torch's global generator (CPU) for deterministic initialisation and sampling.
void seed_torch(uint64_t seed);

}  // namespace fist
