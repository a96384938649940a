#include "fist/runtime/nearest_states.h"

#include <gtest/gtest.h>

#include <cstring>

#include "fist/common/rng.h"
#include "fist/common/test_support.h"

namespace fist {

// Over all coordinates the query (0.9, 9) is nearest (0, 10); over the first one alone, (1, 0).
TEST(NearestStates, EuclideanOverTheLeadingCoordinatesOnly) {
  const std::vector<float> states = {0, 10, 1, 0, 5, 5};
  const float query[2] = {0.9f, 9.f};
  int64_t index = -1;
  float squared = -1;
  NearestStates all(states, 2, LookupDistance::Euclidean, DenseNetwork{}, 1, "test");
  all.nearest(1, query, &index, &squared);
  EXPECT_EQ(index, 0);
  EXPECT_NEAR(squared, 0.81f + 1.f, 1e-5);
  NearestStates first(states, 2, LookupDistance::Euclidean, DenseNetwork{}, 1, "test", 1);
  EXPECT_EQ(first.embed_dim(), 1);
  first.nearest(1, query, &index, &squared);
  EXPECT_EQ(index, 1);
  EXPECT_NEAR(squared, 0.01f, 1e-5);
  EXPECT_NEAR(first.squared_distance(0, 2), 25.f, 1e-5);
  expect_error([&] { NearestStates(states, 2, LookupDistance::Euclidean, DenseNetwork{}, 1, "pool", 3); },
               {"pool", "0..2", "got 3"});
}

}  // namespace fist

namespace fist {

// The scan that keeps its minimum in registers finds what the plain scan finds, the same index
// (the first among equal distances) and the same squared distance, to the bit: on pools of every
// size around the 64-state block, with repeated states (ties) and queries on pooled states.
TEST(NearestStates, RegisterHeldMinimumFindsWhatThePlainScanFinds) {
  Rng rng(4);
  for (const int64_t size : {1, 2, 63, 64, 65, 130, 700}) {
    std::vector<float> states;
    for (int64_t p = 0; p < size; ++p)
      for (int k = 0; k < 3; ++k) states.push_back(static_cast<float>(p % 5 == 4 ? states[static_cast<size_t>((p - 1) * 3 + k)]
                                                                                  : rng.uniform(-2, 2)));
    NearestStates pool(states, 3, LookupDistance::Euclidean, DenseNetwork{}, 1, "test");
    for (int trial = 0; trial < 200; ++trial) {
      float q[3];
      const int64_t on = static_cast<int64_t>(rng.below(static_cast<uint64_t>(size)));
      for (int k = 0; k < 3; ++k) q[k] = trial % 3 == 0 ? pool.embedding(on)[k] : static_cast<float>(rng.uniform(-3, 3));
      float fast = -1, plain = -1;
      const int64_t a = pool.nearest_embedded(q, &fast), b = pool.nearest_embedded_by_full_scan(q, &plain);
      ASSERT_EQ(a, b) << "pool of " << size << ", trial " << trial;
      ASSERT_EQ(std::memcmp(&fast, &plain, sizeof fast), 0) << fast << " vs " << plain;
    }
  }
}

}  // namespace fist
