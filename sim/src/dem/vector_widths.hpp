// What a vectorised loop of the DEM core (contact_lanes.cpp, kick_drift.cpp) is built with:
// GRANPIPE_VECTOR_WIDTHS builds a function once per x86 vector width (AVX-512, AVX2 and the
// baseline's SSE2), the CPU choosing one at load time (GCC's function multiversioning);
// GRANPIPE_IVDEP tells the vectoriser that a loop's columns do not overlap. The files that
// use them are compiled without contraction into FMA (-ffp-contract=off, sim/CMakeLists.txt),
// so every width gives the baseline's bits, and without errno and trapping floating point,
// which the loops' square roots and selects need to vectorise (neither changes a value).
// Other compilers (clang, CI's fuzz builds) get plain functions.
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define GRANPIPE_VECTOR_WIDTHS __attribute__((target_clones("avx512f", "avx2", "default")))
#define GRANPIPE_IVDEP _Pragma("GCC ivdep")
#else
#define GRANPIPE_VECTOR_WIDTHS
#define GRANPIPE_IVDEP
#endif
