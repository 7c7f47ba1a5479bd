#include "allocator_policy.hpp"

#include "granpipe/large_buffer.hpp"

#include <malloc.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace granpipe {

namespace {

constexpr const char* kMarker = "GRANPIPE_ALLOCATOR";

enum class Policy { kSystem, kTuned, kRefused };
Policy g_policy = Policy::kSystem;

}  // namespace

void apply_allocator_policy(char** argv, bool start_again) {
  const char* mode = std::getenv(kMarker);
  if (mode && std::string(mode) == "system") return;
  if (mode && std::string(mode) != "tuned") {
    // A mistyped opt-out must not pass for one. Said before the log exists, in its format.
    std::fprintf(stderr,
                 "[warning] GRANPIPE_ALLOCATOR=%s: expected 'system' (glibc's defaults) or "
                 "nothing; granpipe's malloc setting is used\n",
                 mode);
    mode = nullptr;
  }
#if defined(__GLIBC__)
  if (!mode && start_again) {
    // First start: set the tunable and become the same program again; the marker stops a
    // second round. If the exec fails, the tunable is taken back (this process did not start
    // with it) and the run goes on with the mallopt values alone.
    const char* have = std::getenv("GLIBC_TUNABLES");
    const std::string theirs = have ? have : "";
    ::setenv(kMarker, "tuned", 1);
    if (theirs.find("glibc.malloc.hugetlb") == std::string::npos) {
      const std::string ours = theirs + (theirs.empty() ? "" : ":") + "glibc.malloc.hugetlb=1";
      ::setenv("GLIBC_TUNABLES", ours.c_str(), 1);
      ::execv("/proc/self/exe", argv);
      if (have)
        ::setenv("GLIBC_TUNABLES", theirs.c_str(), 1);
      else
        ::unsetenv("GLIBC_TUNABLES");
    }
  }
  // A sanitizer's allocator answers mallopt with 0 and keeps its own ways.
  const bool set =
      mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
  g_policy = set ? Policy::kTuned : Policy::kRefused;
#else
  (void)argv;
  (void)start_again;
#endif
}

void give_back_kept_memory() {
  large_buffer::detail::give_back_cache();
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

std::string allocator_policy_summary() {
  const char* t = std::getenv("GLIBC_TUNABLES");
  const std::string tunables = "GLIBC_TUNABLES=" + std::string(t ? t : "(none)");
  switch (g_policy) {
    case Policy::kTuned:
      return "malloc: blocks up to 32 MiB from the heap, freed memory kept for the next "
             "frame; " +
             tunables;
    case Policy::kRefused:
      return "malloc: this allocator refused the thresholds (a sanitizer's?); " + tunables;
    case Policy::kSystem:
      break;
  }
  return "malloc: the system's defaults";
}

}  // namespace granpipe
