// For the files whose functions use AVX-512 (decimal_avx512.cpp, token_index_avx512.cpp):
// those functions only, marked GRANPIPE_AVX512, are compiled for it, so that the rest of the
// program (and every inline function those files instantiate) stays baseline x86-64, and
// they are called only where avx512::available() says the CPU runs them.
#pragma once

// GCC 12's own intrinsics start some results from an "undefined" register, which its
// uninitialised-use warnings then report inside the functions that use them (a known false
// positive of those headers).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>

#define GRANPIPE_AVX512 \
  __attribute__((target("avx512f,avx512bw,avx512dq,avx512vl,popcnt,bmi,bmi2")))
/// With VBMI2 as well (byte compression): Ice Lake, Zen 4 and later, not Skylake.
#define GRANPIPE_AVX512_VBMI2 \
  __attribute__((target("avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi2,popcnt,bmi,bmi2")))
