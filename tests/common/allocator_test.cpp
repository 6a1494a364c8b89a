#include "common/allocator.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace uicfit {
namespace {

#if defined(__GLIBC__)
// After tune_allocator a 1 MB block (a fit's Jacobian is 128 kB, a wagon trace a few MB) comes
// from the heap, not from its own mmap (glibc's default above 128 kB), and freeing it keeps the
// memory: the next block of that size is served without growing the process. Against glibc's
// own counters (mallinfo2: hblks = blocks served by mmap, arena = bytes of the main heap).
TEST(Allocator, TunedBlocksComeFromTheHeapAndStayThere) {
  tune_allocator();
  const size_t n = 1 << 20;
  const auto before = mallinfo2();
  char* p = static_cast<char*>(std::malloc(n));
  ASSERT_NE(p, nullptr);
  std::memset(p, 1, n);
  const auto during = mallinfo2();
  EXPECT_EQ(during.hblks, before.hblks) << "a 1 MB block was served by mmap: tune_allocator had no effect";
  std::free(p);
  const auto after = mallinfo2();
  EXPECT_GE(after.arena, during.arena) << "the freed block was returned to the kernel";
}
#endif

}  // namespace
}  // namespace uicfit
