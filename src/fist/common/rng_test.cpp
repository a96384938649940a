#include "fist/common/rng.h"

#include <gtest/gtest.h>

#include <cmath>

namespace fist {

TEST(Rng, SameSeedSameStream) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    (void)c;
  }
  EXPECT_NE(Rng(42).next_u64(), Rng(43).next_u64());
}

TEST(Rng, UniformAndNormalMoments) {
  Rng rng(7);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const double z = rng.normal();
    sn += z;
    sn2 += z * z;
  }
  EXPECT_NEAR(su / n, 0.5, 0.005);
  EXPECT_NEAR(sn / n, 0.0, 0.01);
  EXPECT_NEAR(sn2 / n, 1.0, 0.01);
}

TEST(Rng, StateRoundTripResumesExactly) {
  Rng a(5);
  a.normal();  // leaves a cached spare
  const auto st = a.state();
  const double x1 = a.normal(), x2 = a.uniform();
  Rng b(0);
  b.set_state(st);
  EXPECT_EQ(x1, b.normal());
  EXPECT_EQ(x2, b.uniform());
}

TEST(Rng, BelowIsInRangeAndCoversAll) {
  Rng rng(1);
  int counts[7] = {0};
  for (int i = 0; i < 7000; ++i) {
    const auto k = rng.below(7);
    ASSERT_LT(k, 7u);
    counts[k]++;
  }
  for (int c : counts) EXPECT_GT(c, 800);
}

}  // namespace fist
