#include "memory_probe.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>

namespace granpipe::memory {

namespace {
/// The largest peak_bytes() seen just before a reset.
std::atomic<std::int64_t> g_before_resets{-1};

void fold_peak() {
  const std::int64_t now = peak_bytes();
  std::int64_t seen = g_before_resets.load();
  while (now > seen && !g_before_resets.compare_exchange_weak(seen, now)) {
  }
}
}  // namespace

std::int64_t resident_bytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return -1;
  long long size = 0, resident = -1;
  const int got = std::fscanf(f, "%lld %lld", &size, &resident);
  std::fclose(f);
  if (got != 2 || resident < 0) return -1;
  return resident * static_cast<std::int64_t>(sysconf(_SC_PAGESIZE));
}

bool reset_peak() {
  fold_peak();
  std::FILE* f = std::fopen("/proc/self/clear_refs", "w");
  if (!f) return false;
  const bool ok = std::fputs("5", f) >= 0;
  return std::fclose(f) == 0 && ok;
}

std::int64_t peak_bytes() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return -1;
  return static_cast<std::int64_t>(u.ru_maxrss) * 1024;  // KiB on Linux
}

std::int64_t process_peak_bytes() {
  return std::max(g_before_resets.load(), peak_bytes());
}

}  // namespace granpipe::memory
