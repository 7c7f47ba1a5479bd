// The process's resident memory (Linux), for the per-node costs in results.h5's provenance:
// the peak is reset to the current size before a node and read after it, so the rise is the
// most that node held at once beyond what was resident when it began.
//
// The reset is the kernel's, and it is what getrusage and a parent's wait4 see: after one,
// `/usr/bin/time -f %M` reports only the peak since the last node began (1.60 GB where the
// process had held 2.12 GB at 10⁶ disks). So reset_peak() first folds the peak so far into
// process_peak_bytes(), which the run reports as the process's.
#pragma once

#include <cstdint>

namespace granpipe::memory {

/// Resident set size now (/proc/self/statm), or -1 when unknown.
std::int64_t resident_bytes();
/// Sets the peak (VmHWM, getrusage's ru_maxrss) to the current size (/proc/self/clear_refs
/// "5", Linux 4.0+). False when the kernel refuses: the peak is then the process's.
bool reset_peak();
/// The peak resident size since the process began or the last reset_peak(), or -1.
std::int64_t peak_bytes();
/// The peak resident size since the process began, across every reset_peak(), or -1.
std::int64_t process_peak_bytes();

}  // namespace granpipe::memory
