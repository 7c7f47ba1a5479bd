#include "allocator_policy.hpp"

#include <malloc.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

namespace granpipe {

namespace {
constexpr const char* kMarker = "GRANPIPE_ALLOCATOR";
bool g_tuned = false;  // the mallopt values are set
}  // namespace

void apply_allocator_policy(char** argv) {
  const char* mode = std::getenv(kMarker);
  if (mode && std::string(mode) == "system") return;
#if defined(__GLIBC__)
  if (!mode) {
    // First start: set the tunable and become the same program again. The marker stops a
    // second round; if the exec fails, the run goes on with the mallopt values alone.
    const char* have = std::getenv("GLIBC_TUNABLES");
    std::string tunables = have ? have : "";
    if (tunables.find("glibc.malloc.hugetlb") == std::string::npos) {
      tunables += (tunables.empty() ? "" : ":") + std::string("glibc.malloc.hugetlb=1");
      ::setenv("GLIBC_TUNABLES", tunables.c_str(), 1);
      ::setenv(kMarker, "tuned", 1);
      ::execv("/proc/self/exe", argv);
    }
    ::setenv(kMarker, "tuned", 1);
  }
  g_tuned = mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
#endif
}

std::string allocator_policy_summary() {
  const char* t = std::getenv("GLIBC_TUNABLES");
  if (!g_tuned) return "malloc: the system's defaults";
  return "malloc: blocks up to 32 MiB from the heap, freed memory kept for the next frame; "
         "GLIBC_TUNABLES=" +
         std::string(t ? t : "(none)");
}

}  // namespace granpipe
