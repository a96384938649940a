#include "fist/models/allocator.h"

#include <cstdlib>  // defines __GLIBC__ where glibc is the C library, which the #if below tests

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace fist {

bool keep_freed_memory_for_reuse() {
#if defined(__GLIBC__)
  // 32 MiB is glibc's largest mmap threshold on 64-bit; setting it also stops the dynamic
  // threshold adjustment. The trim threshold keeps freed top-of-heap memory mapped.
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024) == 1;
  return mmap_ok && trim_ok;
#else
  return false;
#endif
}

}  // namespace fist
