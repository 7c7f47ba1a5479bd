// The frame index's scan skips a frame's data lines 64 bytes at a time, from two masks of
// each block: where its newlines are, and which of its bytes could start a data line. They
// are made a batch of blocks at a time, with SSE2 (every x86-64) or with AVX-512 where the
// CPU has it: one load and three compares a block instead of about forty instructions,
// which made the scan compute-bound below what the page cache delivers.
#pragma once

#include <cstddef>
#include <cstdint>

#include "byte_masks.hpp"
#include "decimal_avx512.hpp"

#if GRANPIPE_DELIMITED_DECIMALS
namespace granpipe::io::lammps {

/// The masks of a batch of blocks.
struct LineMasks {
  static constexpr std::size_t kBlocks = 64;
  std::uint64_t newlines[kBlocks];  ///< bit j of [i]: p[64 i + j] is '\n'
  std::uint64_t starts[kBlocks];    ///< bit j of [i]: p[64 i + j + 1] is a digit or '-'
  std::uint8_t counts[kBlocks];     ///< the newlines of block i
};

/// The masks of the `blocks` (at most LineMasks::kBlocks) 64-byte blocks from p; a digit or
/// '-' is the scan's rule for the first byte of a data line. Reads 64 blocks + 1 bytes.
inline void line_masks_baseline(const char* p, std::size_t blocks, LineMasks& out) {
  for (std::size_t i = 0; i < blocks; ++i, p += 64) {
    out.newlines[i] = byte_mask(p, '\n');
    out.counts[i] = static_cast<std::uint8_t>(bit_count(out.newlines[i]));
    std::uint64_t m = 0;
    for (int q = 0; q < 4; ++q) {
      const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 1 + 16 * q));
      const __m128i digit = _mm_and_si128(_mm_cmpgt_epi8(b, _mm_set1_epi8('0' - 1)),
                                          _mm_cmplt_epi8(b, _mm_set1_epi8('9' + 1)));
      const __m128i start = _mm_or_si128(digit, _mm_cmpeq_epi8(b, _mm_set1_epi8('-')));
      m |= static_cast<std::uint64_t>(static_cast<unsigned>(_mm_movemask_epi8(start))) << 16 * q;
    }
    out.starts[i] = m;
  }
}

#if GRANPIPE_AVX512_DECIMALS
/// line_masks_baseline with AVX-512 (line_masks_avx512.cpp). Call only where
/// avx512::available().
void line_masks_avx512(const char* p, std::size_t blocks, LineMasks& out);
#endif

inline void line_masks(const char* p, std::size_t blocks, LineMasks& out) {
#if GRANPIPE_AVX512_DECIMALS
  if (avx512::available()) return line_masks_avx512(p, blocks, out);
#endif
  line_masks_baseline(p, blocks, out);
}

}  // namespace granpipe::io::lammps
#endif  // GRANPIPE_DELIMITED_DECIMALS
