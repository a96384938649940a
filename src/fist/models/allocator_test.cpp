#include "fist/models/allocator.h"

#include <cstdlib>

#include <gtest/gtest.h>

namespace fist {
namespace {

// Training loops rely on this to stop paying page faults every step; it must take effect on glibc,
// not fall through to the no-op of other C libraries.
TEST(Allocator, TunesTheHeapOnGlibc) {
#if defined(__GLIBC__)
  EXPECT_TRUE(keep_freed_memory_for_reuse());
  EXPECT_TRUE(keep_freed_memory_for_reuse());  // safe to call again
#else
  GTEST_SKIP() << "not glibc: the heap tuning is a no-op here";
#endif
}

}  // namespace
}  // namespace fist
