#include "common/allocator.hpp"

// A standard header first: it defines __GLIBC__ (through <features.h>), which the test below
// needs. Without it the test was false and tune_allocator compiled to nothing (issue #17).
#include <cstdlib>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace uicfit {

void tune_allocator() {
#if defined(__GLIBC__)
  mallopt(M_TRIM_THRESHOLD, 256 << 20);  // bytes of freed top of heap kept
  mallopt(M_MMAP_THRESHOLD, 32 << 20);   // bytes: smaller blocks come from the heap (glibc's documented cap)
  mallopt(M_TOP_PAD, 16 << 20);          // bytes added to each heap growth
#endif
}

}  // namespace uicfit
