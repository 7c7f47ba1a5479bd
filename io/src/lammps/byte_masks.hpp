// 64-byte masks (bit i: byte i matches) for the dump scanners: SSE2, which every x86-64 has,
// without a CPU check. Elsewhere GRANPIPE_DELIMITED_DECIMALS is undefined and the scanners
// take their byte-at-a-time paths.
#pragma once

#include <cstdint>

#include "decimal.hpp"

#if GRANPIPE_DELIMITED_DECIMALS
namespace granpipe::io::lammps {

/// Bit i set where p[i] == c, for the 64 bytes at p.
inline std::uint64_t byte_mask(const char* p, char c) {
  std::uint64_t m = 0;
  for (int q = 0; q < 4; ++q) {
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * q));
    m |= static_cast<std::uint64_t>(
             static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(b, _mm_set1_epi8(c)))))
         << 16 * q;
  }
  return m;
}

/// The set bits of m (std::popcount is a library call on baseline x86-64, without POPCNT).
inline int bit_count(std::uint64_t m) {
  m -= (m >> 1) & 0x5555555555555555;
  m = (m & 0x3333333333333333) + ((m >> 2) & 0x3333333333333333);
  m = (m + (m >> 4)) & 0x0F0F0F0F0F0F0F0F;
  return static_cast<int>((m * 0x0101010101010101) >> 56);
}

}  // namespace granpipe::io::lammps
#endif
