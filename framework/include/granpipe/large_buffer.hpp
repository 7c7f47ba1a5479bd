// Storage for large column buffers (a column of 10^6 3-vectors is 24 MB).
//
// Why not plain malloc: a reader makes a fresh frame of such columns for every frame it reads,
// and the frame before is freed. Through malloc, each buffer was either a fresh mmap, paying a
// page fault and a kernel zeroing per 4 KiB on first touch (half the time of parsing a dump
// frame), or heap memory that grew from frame to frame. Here a buffer is mapped on a 2 MiB
// boundary and offered as transparent huge pages (one fault per 2 MiB), and freed buffers are
// kept in a small bounded cache and handed to the next request of the same size, which then
// costs nothing at all.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace granpipe::large_buffer {

inline constexpr std::size_t kFrom = std::size_t{4} << 20;  ///< smaller requests use malloc
inline constexpr std::size_t kPage = std::size_t{2} << 20;  ///< a transparent huge page
inline constexpr std::size_t kCacheBytes = std::size_t{512} << 20;
inline constexpr std::size_t kCacheBlocks = 32;

inline std::size_t rounded(std::size_t bytes) {
  return (bytes + kPage - 1) / kPage * kPage;
}

namespace detail {

inline void* map(std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  void* raw =
      ::mmap(nullptr, bytes + kPage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const auto r = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t a = (r + kPage - 1) / kPage * kPage;
  if (a > r) ::munmap(raw, a - r);
  if (const std::size_t tail = r + bytes + kPage - (a + bytes); tail)
    ::munmap(reinterpret_cast<void*>(a + bytes), tail);
  ::madvise(reinterpret_cast<void*>(a), bytes, MADV_HUGEPAGE);  // advice: failure changes nothing
  return reinterpret_cast<void*>(a);
#else
  void* p = std::aligned_alloc(kPage, bytes);
  if (!p) throw std::bad_alloc();
  return p;
#endif
}

inline void unmap(void* p, std::size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  ::munmap(p, bytes);
#else
  (void)bytes;
  std::free(p);
#endif
}

/// Freed blocks by rounded size, oldest first; at most kCacheBlocks and kCacheBytes.
struct Cache {
  struct Block {
    void* p;
    std::size_t bytes;
  };
  std::mutex mutex;
  std::vector<Block> blocks;
  std::size_t total = 0;
};

/// Never destroyed: a column freed during static destruction (or by a plugin unloading at
/// exit) must still find it. Its blocks go back to the kernel with the process.
inline Cache& cache() {
  static Cache* c = new Cache;
  return *c;
}

}  // namespace detail

/// At least `bytes` bytes on a 2 MiB boundary, contents unspecified.
inline void* allocate(std::size_t bytes) {
  const std::size_t n = rounded(bytes);
  detail::Cache& c = detail::cache();
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    for (std::size_t k = c.blocks.size(); k-- > 0;)
      if (c.blocks[k].bytes == n) {
        void* p = c.blocks[k].p;
        c.total -= n;
        c.blocks.erase(c.blocks.begin() + static_cast<std::ptrdiff_t>(k));
        return p;
      }
  }
  return detail::map(n);
}

/// Returns a block from allocate(bytes) (the same `bytes`).
inline void deallocate(void* p, std::size_t bytes) noexcept {
  const std::size_t n = rounded(bytes);
  detail::Cache& c = detail::cache();
  std::vector<detail::Cache::Block> evicted;
  try {
    std::lock_guard<std::mutex> lock(c.mutex);
    c.blocks.push_back({p, n});
    c.total += n;
    while (c.total > kCacheBytes || c.blocks.size() > kCacheBlocks) {
      evicted.push_back(c.blocks.front());
      c.total -= c.blocks.front().bytes;
      c.blocks.erase(c.blocks.begin());
    }
  } catch (...) {  // no room to remember it: give it back
    detail::unmap(p, n);
    return;
  }
  for (const auto& b : evicted) detail::unmap(b.p, b.bytes);
}

}  // namespace granpipe::large_buffer
