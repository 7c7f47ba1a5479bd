#include "token_index.hpp"

#if GRANPIPE_AVX512_DECIMALS
#include "avx512_target.hpp"

namespace granpipe::io::lammps {

struct TokenIndexAvx512 {
  /// The masks of the 64 bytes at p + b, made final by the scan; returns where tokens start.
  GRANPIPE_AVX512 static std::uint64_t block(TokenIndex::Scan& scan, const char* p, std::size_t b,
                                             std::size_t n, std::uint64_t& nl) {
    // The token index's four separators, each the entry of its low nibble (as in
    // decimal_avx512.cpp).
    const __m512i separators = _mm512_broadcast_i32x4(
        _mm_setr_epi8(' ', 0, 0, 0, 0, 0, 0, 0, 0, '\t', '\n', 0, 0, '\r', 0, 0));
    const __m512i z = _mm512_loadu_si512(p + b);
    std::uint64_t sep = _mm512_cmpeq_epi8_mask(_mm512_shuffle_epi8(separators, z), z);
    nl = _mm512_cmpeq_epi8_mask(z, _mm512_set1_epi8('\n'));
    std::uint64_t cr = _mm512_cmpeq_epi8_mask(z, _mm512_set1_epi8('\r'));
    return scan.block(b, n, sep, nl, cr);
  }

  GRANPIPE_AVX512 static void build(TokenIndex& index, const char* p, std::size_t n) {
    // The start offsets of a block's sixteen dwords, and their step.
    const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    const __m512i sixteen = _mm512_set1_epi32(16);
    TokenIndex::Scan scan = index.begin(n);
    std::size_t tokens = 0, lines = 0;
    for (std::size_t b = 0; b < n; b += 64) {
      std::uint64_t nl;
      const std::uint64_t first = block(scan, p, b, n, nl);
      // Sixteen bytes at a time: their offsets where a token starts, packed to the front and
      // stored whole (the dwords past the count are overwritten next, or never read).
      __m512i at = _mm512_add_epi32(iota, _mm512_set1_epi32(static_cast<int>(b)));
      for (int q = 0; q < 4; ++q, at = _mm512_add_epi32(at, sixteen)) {
        const auto m = static_cast<__mmask16>(first >> (16 * q));
        _mm512_storeu_si512(index.starts_.data() + tokens, _mm512_maskz_compress_epi32(m, at));
        tokens += static_cast<std::size_t>(__builtin_popcount(m));
      }
      for (; nl; nl &= nl - 1)
        index.newlines_[lines++] =
            static_cast<std::uint32_t>(b) + static_cast<std::uint32_t>(__builtin_ctzll(nl));
    }
    index.tokens_ = tokens;
    index.lines_ = lines;
    index.end(scan);
  }

  /// build() with the offsets packed as bytes, all 64 in one instruction, then widened to
  /// dwords: a block of about seven tokens and one line end needs one widening of each, and
  /// no branch on the count.
  GRANPIPE_AVX512_VBMI2 static void build_vbmi2(TokenIndex& index, const char* p, std::size_t n) {
    alignas(64) static constexpr std::uint8_t kIota[64] = {
        0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21,
        22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43,
        44, 45, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63};
    const __m512i iota = _mm512_load_si512(kIota);
    TokenIndex::Scan scan = index.begin(n);
    std::size_t tokens = 0, lines = 0;
    for (std::size_t b = 0; b < n; b += 64) {
      std::uint64_t nl;
      const std::uint64_t first = block(scan, p, b, n, nl);
      const __m512i base = _mm512_set1_epi32(static_cast<int>(b));
      tokens += widen(_mm512_maskz_compress_epi8(first, iota), first, base,
                      index.starts_.data() + tokens);
      lines +=
          widen(_mm512_maskz_compress_epi8(nl, iota), nl, base, index.newlines_.data() + lines);
    }
    index.tokens_ = tokens;
    index.lines_ = lines;
    index.end(scan);
  }

  /// Stores base + each of the first popcount(mask) bytes of `packed` as dwords at out,
  /// sixteen at a time (up to fifteen more are written past them); returns their count.
  GRANPIPE_AVX512_VBMI2 static std::size_t widen(__m512i packed, std::uint64_t mask, __m512i base,
                                                 std::uint32_t* out) {
    const auto count = static_cast<std::size_t>(__builtin_popcountll(mask));
    auto store = [&](std::size_t at, __m128i bytes) GRANPIPE_AVX512_VBMI2 {
      _mm512_storeu_si512(out + at, _mm512_add_epi32(base, _mm512_cvtepu8_epi32(bytes)));
    };
    store(0, _mm512_castsi512_si128(packed));
    if (count > 16) [[unlikely]] {  // short tokens ("0 0 0") or empty lines
      store(16, _mm512_extracti32x4_epi32(packed, 1));
      if (count > 32) store(32, _mm512_extracti32x4_epi32(packed, 2));
      if (count > 48) store(48, _mm512_extracti32x4_epi32(packed, 3));
    }
    return count;
  }
};

void build_avx512(TokenIndex& index, const char* p, std::size_t n) {
  TokenIndexAvx512::build(index, p, n);
}
void build_avx512_vbmi2(TokenIndex& index, const char* p, std::size_t n) {
  TokenIndexAvx512::build_vbmi2(index, p, n);
}

}  // namespace granpipe::io::lammps
#endif
