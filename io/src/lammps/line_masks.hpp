// The frame index's scan skips a frame's data lines 64 bytes at a time, from two masks of
// each block: where its newlines are, and which of its bytes could start a data line. With
// SSE2 (every x86-64) they are made block by block; with AVX-512, where the CPU has it, a
// batch of blocks at a time, with one load and three compares a block instead of about
// forty instructions, which had made the scan compute-bound below what the page cache
// delivers.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "byte_masks.hpp"
#include "decimal_avx512.hpp"

#if GRANPIPE_DELIMITED_DECIMALS
namespace granpipe::io::lammps {

/// The masks of the 64-byte block at p: bit j of `newlines` is set where p[j] is '\n', and
/// bit j of `starts` where p[j + 1] is a digit or '-' (the scan's rule for the first byte of
/// a data line). Reads 65 bytes. SSE2.
inline void block_masks(const char* p, std::uint64_t& newlines, std::uint64_t& starts) {
  newlines = byte_mask(p, '\n');
  starts = 0;
  for (int q = 0; q < 4; ++q) {
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 1 + 16 * q));
    const __m128i digit = _mm_and_si128(_mm_cmpgt_epi8(b, _mm_set1_epi8('0' - 1)),
                                        _mm_cmplt_epi8(b, _mm_set1_epi8('9' + 1)));
    const __m128i start = _mm_or_si128(digit, _mm_cmpeq_epi8(b, _mm_set1_epi8('-')));
    starts |= static_cast<std::uint64_t>(static_cast<unsigned>(_mm_movemask_epi8(start))) << 16 * q;
  }
}

/// The masks of a batch of consecutive blocks, and their newline counts.
struct LineMasks {
  static constexpr std::size_t kBlocks = 64;
  std::uint64_t newlines[kBlocks];
  std::uint64_t starts[kBlocks];
  std::uint8_t counts[kBlocks];
};

/// The scan's masks block by block, with SSE2, as it asks for them (`count` -1: the scan
/// counts the newlines it takes, once).
struct BlockByBlock {
  void next(const char* b, const char*, std::uint64_t& newlines, std::uint64_t& starts,
            int& count) {
    block_masks(b, newlines, starts);
    count = -1;
  }
};

#if GRANPIPE_AVX512_DECIMALS
/// The masks of the `blocks` (at most LineMasks::kBlocks) 64-byte blocks from p, as
/// block_masks makes them, and their newline counts, with AVX-512 (line_masks_avx512.cpp).
/// Reads 64 blocks + 1 bytes. Call only where avx512::available().
void line_masks_avx512(const char* p, std::size_t blocks, LineMasks& out);

/// The scan's masks by line_masks_avx512, a batch ahead: 4 KiB, so that a stop early in one
/// (a blank or comment line among the data) wastes little. The scan asks for consecutive
/// blocks, up to 65 bytes before `end`.
struct Batched {
  LineMasks m;
  std::size_t i = 0, n = 0;
  void next(const char* b, const char* end, std::uint64_t& newlines, std::uint64_t& starts,
            int& count) {
    if (i == n) {
      n = std::min(LineMasks::kBlocks, static_cast<std::size_t>(end - b - 65) / 64 + 1);
      line_masks_avx512(b, n, m);
      i = 0;
    }
    newlines = m.newlines[i];
    starts = m.starts[i];
    count = m.counts[i];
    ++i;
  }
};
#endif

}  // namespace granpipe::io::lammps
#endif  // GRANPIPE_DELIMITED_DECIMALS
