#pragma once

#include <string>

namespace granpipe {

/// How granpipe asks glibc's malloc for memory, set once at the start of a process.
///
/// A frame's nodes allocate and free their tables and scratch every frame: at 10^6 particles
/// about 1.5 GB a frame. Columns of 4 MiB and more come from large_buffer.hpp (huge pages,
/// recycled); the rest (smaller columns, plugins' scratch, CGAL, HDF5) from malloc. With
/// glibc's defaults, malloc maps large blocks fresh and hands freed memory back, so every
/// frame takes those pages from the kernel again, 4 KiB at a time, and on a virtual machine
/// each such page fault is expensive (about 8-9 us here: 0.49 GB/s, bench_framework).
/// Two settings avoid most of it, measured in bench/README.md ("Memory from the kernel"):
///   - blocks up to 32 MiB (glibc's largest such threshold) come from the heap, and freed
///     memory stays there for the next frame (mallopt: M_MMAP_THRESHOLD, M_TRIM_THRESHOLD);
///   - fresh memory comes in transparent huge pages where the kernel offers them ("madvise"
///     mode), one fault for 2 MiB (the glibc tunable glibc.malloc.hugetlb=1). Tunables are
///     read only when a process starts, so with `start_again` the process executes itself
///     once more with it set (main: for `run` and `simulate`; the second load of the
///     libraries costs 20-70 ms, which `inspect` or `--version` should not pay).
/// Results do not depend on either. The environment variable GRANPIPE_ALLOCATOR=system keeps
/// glibc's defaults (another value is warned about and ignored); a GLIBC_TUNABLES of the
/// user's own that names hugetlb is left as it is.
///
/// Call first in main(), before MPI or threads start: when it starts again it does not return
/// the first time (the process image is replaced), and the second time it only sets the
/// mallopt values.
void apply_allocator_policy(char** argv, bool start_again);

/// Gives back to the kernel what the frames kept for reuse: the large-buffer cache and malloc's
/// freed heap. For the end of a run's frames, before results.h5 is assembled, which would
/// otherwise hold its buffers on top of memory no frame will ask for again.
void give_back_kept_memory();

/// What apply_allocator_policy set, in a line for the log (-v) and the run's provenance.
std::string allocator_policy_summary();

}  // namespace granpipe
