// Storage for large column buffers (a column of 10^6 3-vectors is 24 MB).
//
// Why not plain malloc: a reader makes a fresh frame of such columns for every frame it reads,
// and the frame before is freed. Through malloc, each buffer was either a fresh mmap, paying a
// page fault and a kernel zeroing per 4 KiB on first touch (half the time of parsing a dump
// frame), or heap memory that grew from frame to frame. Here a buffer is mapped on a 2 MiB
// boundary and offered as transparent huge pages (one fault per 2 MiB), and freed buffers are
// kept in a small bounded cache and handed to the next request of the same size, which then
// costs nothing at all.
//
// One cache for the process: this header is compiled into every shared object, and each
// would otherwise keep its own (plugins are built with hidden visibility), up to kCacheBytes
// apiece, and one plugin's output freed by the host would never be reused by that plugin.
// So a plugin's init hands its allocate/deallocate over to the host's (use_host, through
// gp_host_api); before that, or under an older host, a shared object uses its own.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <new>
#include <utility>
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

/// The host's allocate and deallocate, once use_host has been called in this shared object.
struct HostBuffers {
  std::atomic<void* (*)(std::uint64_t)> take{nullptr};
  std::atomic<void (*)(void*, std::uint64_t)> give{nullptr};
};
inline HostBuffers& host_buffers() {
  static HostBuffers h;
  return h;
}

/// Whether a block's tail can be given back on its own (mapped blocks, not aligned_alloc's).
#if defined(__linux__) && defined(MADV_HUGEPAGE)
inline constexpr bool kCanCut = true;
#else
inline constexpr bool kCanCut = false;
#endif

/// Gives back the pages of a block from `keep` bytes on (both multiples of kPage), so that the
/// block's start serves a smaller request.
inline void cut(void* p, std::size_t bytes, std::size_t keep) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  ::munmap(static_cast<char*>(p) + keep, bytes - keep);
#else
  (void)p, (void)bytes, (void)keep;
#endif
}

/// What this shared object's cache holds now (for tests).
inline std::size_t cached_bytes() {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.total;
}

/// This shared object's own cache: what the host's functions run on. The cache holds memory
/// the process already has, and is spent before any is mapped anew: a block of the same size
/// (the frame after asks again for what the frame before freed), else the smallest larger
/// block cut to size (none of its pages faults again), else the oldest blocks are given back
/// for at least what is mapped, so that the cache never adds to the process's peak.
inline void* allocate_here(std::size_t bytes) {
  const std::size_t n = rounded(bytes);
  Cache& c = cache();
  std::vector<Cache::Block> drained;
  drained.reserve(kCacheBlocks + 1);  // no allocation under the lock
  Cache::Block larger{nullptr, 0};
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    auto take = [&](std::size_t k) {
      const Cache::Block b = c.blocks[k];
      c.total -= b.bytes;
      c.blocks.erase(c.blocks.begin() + static_cast<std::ptrdiff_t>(k));
      return b;
    };
    for (std::size_t k = c.blocks.size(); k-- > 0;)
      if (c.blocks[k].bytes == n) return take(k).p;
    std::size_t best = c.blocks.size();
    for (std::size_t k = 0; k < c.blocks.size(); ++k)
      if (c.blocks[k].bytes > n &&
          (best == c.blocks.size() || c.blocks[k].bytes < c.blocks[best].bytes))
        best = k;
    if (kCanCut && best < c.blocks.size()) larger = take(best);
    for (std::size_t freed = 0; !larger.p && freed < n && !c.blocks.empty();) {
      drained.push_back(take(0));
      freed += drained.back().bytes;
    }
  }
  if (larger.p) {
    cut(larger.p, larger.bytes, n);
    return larger.p;
  }
  for (const auto& b : drained) unmap(b.p, b.bytes);
  return map(n);
}

/// Unmaps every block this shared object's cache holds (the host's, at the end of a run's
/// frames).
inline void give_back_cache() noexcept {
  Cache& c = cache();
  std::vector<Cache::Block> all;
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    all.swap(c.blocks);
    c.total = 0;
  }
  for (const auto& b : all) unmap(b.p, b.bytes);
}

inline void deallocate_here(void* p, std::size_t bytes) noexcept {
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

}  // namespace detail

/// Serves this shared object's blocks from the host's functions (a plugin's init). Blocks
/// taken before are plain mappings of the same rounding, so either side may free them.
inline void use_host(void* (*take)(std::uint64_t), void (*give)(void*, std::uint64_t)) {
  detail::host_buffers().give.store(give);
  detail::host_buffers().take.store(take);
}

/// At least `bytes` bytes on a 2 MiB boundary, contents unspecified.
inline void* allocate(std::size_t bytes) {
  if (const auto take = detail::host_buffers().take.load()) {
    if (void* p = take(bytes)) return p;
    throw std::bad_alloc();
  }
  return detail::allocate_here(bytes);
}

/// Returns a block from allocate(bytes) (the same `bytes`).
inline void deallocate(void* p, std::size_t bytes) noexcept {
  if (const auto give = detail::host_buffers().give.load()) return give(p, bytes);
  detail::deallocate_here(p, bytes);
}

/// A std::allocator whose large blocks (kFrom and more) come from allocate() above, and whose
/// elements are left uninitialised unless a value is given: a vector that writes every
/// element should not pay for zeroing (and touching) a large buffer first.
template <class T>
struct Allocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = Allocator<U>;
  };
  using std::allocator<T>::allocator;
  T* allocate(std::size_t n) {
    if (n * sizeof(T) < kFrom) return std::allocator<T>::allocate(n);
    return static_cast<T*>(large_buffer::allocate(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < kFrom)
      std::allocator<T>::deallocate(p, n);
    else
      large_buffer::deallocate(p, n * sizeof(T));
  }
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};

}  // namespace granpipe::large_buffer

namespace granpipe {

/// A vector for a measure's per-frame scratch. Its large buffers are the process's recycled
/// ones (above), so scratch freed when compute() returns is what the nodes after it, and this
/// measure on the next frame, are served from: a measure that kept its large scratch in
/// std::vector members instead held it, resident, through every other node of the frame
/// (coordination's edge lists: about 200 MB at 10⁶ disks). resize() leaves new elements of
/// trivial types uninitialised; assign() or resize(n, value) gives them a value.
template <class T>
using LargeVector = std::vector<T, large_buffer::Allocator<T>>;

}  // namespace granpipe
