#include "fist/runtime/nearest_states.h"

#include <gtest/gtest.h>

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
