// The SDK's large buffers (granpipe/large_buffer.hpp): the cache of freed blocks is spent
// before anything is mapped anew, so it reuses what it can and never adds to the peak.
#include "granpipe/large_buffer.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

using namespace granpipe;
namespace lb = granpipe::large_buffer;

namespace {
constexpr std::size_t MiB = std::size_t{1} << 20;
}

TEST(LargeBuffer, AFreedBlockServesTheSameSizeAgain) {
  void* a = lb::allocate(8 * MiB);
  std::memset(a, 1, 8 * MiB);
  lb::deallocate(a, 8 * MiB);
  void* b = lb::allocate(8 * MiB - 100);  // rounded to the same 8 MiB
  EXPECT_EQ(b, a);
  lb::deallocate(b, 8 * MiB - 100);
}

TEST(LargeBuffer, ALargerFreedBlockIsCutToASmallerRequest) {
  void* a = lb::allocate(20 * MiB);
  lb::deallocate(a, 20 * MiB);
  const std::size_t before = lb::detail::cached_bytes();
  void* b = lb::allocate(18 * MiB);  // (blocks left by other tests here are smaller)
  if (!lb::detail::kCanCut) GTEST_SKIP() << "blocks cannot be cut here";
  EXPECT_EQ(b, a) << "the smallest larger block, cut to size";
  EXPECT_EQ(lb::detail::cached_bytes(), before - 20 * MiB) << "the whole block left the cache";
  std::memset(b, 2, 18 * MiB);  // the part kept is still mapped
  lb::deallocate(b, 18 * MiB);
  EXPECT_EQ(lb::detail::cached_bytes(), before - 2 * MiB) << "it comes back at its new size";
}

TEST(LargeBuffer, AMissGivesTheCacheBackBeforeMapping) {
  for (int k = 0; k < 3; ++k) lb::deallocate(lb::allocate(6 * MiB), 6 * MiB);
  void* a = lb::allocate(4 * MiB), *b = lb::allocate(4 * MiB);
  lb::deallocate(a, 4 * MiB);
  lb::deallocate(b, 4 * MiB);
  ASSERT_GT(lb::detail::cached_bytes(), 0u);
  // Larger than anything cached (and than the cache's bound): nothing fits, so everything
  // cached is given back first; the new block's pages are not touched.
  const std::size_t huge = lb::kCacheBytes + 64 * MiB;
  void* h = lb::allocate(huge);
  EXPECT_EQ(lb::detail::cached_bytes(), 0u);
  lb::deallocate(h, huge);  // over the bound: given back at once
  EXPECT_EQ(lb::detail::cached_bytes(), 0u);
}

TEST(LargeBuffer, ALargeVectorsBufferGoesBackToTheCacheAndServesTheNextOne) {
  // A measure's scratch in a LargeVector, freed when compute() returns, is what the next
  // node's large columns and vectors are served from.
  const double* first = nullptr;
  std::size_t cached = 0;
  {
    LargeVector<double> scratch(MiB);  // 8 MiB
    scratch.back() = 1.0;
    first = scratch.data();
    cached = lb::detail::cached_bytes();
  }
  EXPECT_EQ(lb::detail::cached_bytes(), cached + 8 * MiB) << "the freed buffer is cached";
  LargeVector<std::int64_t> next;
  next.resize(MiB);
  EXPECT_EQ(static_cast<const void*>(next.data()), static_cast<const void*>(first));
  EXPECT_EQ(lb::detail::cached_bytes(), cached);
}

TEST(LargeBuffer, ASmallLargeVectorUsesTheHeap) {
  const std::size_t cached = lb::detail::cached_bytes();
  {
    LargeVector<double> small(lb::kFrom / sizeof(double) - 1, 2.0);
    EXPECT_EQ(small.front(), 2.0);
    EXPECT_NE(reinterpret_cast<std::uintptr_t>(small.data()) % lb::kPage, 0u)
        << "a heap block, not a 2 MiB-aligned mapping";
  }
  EXPECT_EQ(lb::detail::cached_bytes(), cached);
}

TEST(LargeBuffer, GivingBackTheCacheEmptiesIt) {
  lb::deallocate(lb::allocate(8 * MiB), 8 * MiB);
  ASSERT_GE(lb::detail::cached_bytes(), 8 * MiB);
  lb::detail::give_back_cache();
  EXPECT_EQ(lb::detail::cached_bytes(), 0u);
  void* a = lb::allocate(8 * MiB);  // mapped afresh, and usable
  std::memset(a, 3, 8 * MiB);
  lb::deallocate(a, 8 * MiB);
}
