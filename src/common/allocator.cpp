#include "common/allocator.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace uicfit {

void tune_allocator() {
#if defined(__GLIBC__)
  mallopt(M_TRIM_THRESHOLD, 256 << 20);  // bytes of freed top of heap kept
  mallopt(M_MMAP_THRESHOLD, 64 << 20);   // bytes: smaller blocks come from the heap
  mallopt(M_TOP_PAD, 16 << 20);          // bytes added to each heap growth
#endif
}

}  // namespace uicfit
