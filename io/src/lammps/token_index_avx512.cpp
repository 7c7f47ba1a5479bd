#include "token_index.hpp"

#if GRANPIPE_AVX512_DECIMALS
#include "avx512_target.hpp"

namespace granpipe::io::lammps {

struct TokenIndexAvx512 {
  GRANPIPE_AVX512 static void build(TokenIndex& index, const char* p, std::size_t n) {
    // The token index's four separators, each the entry of its low nibble (as in
    // decimal_avx512.cpp); the start offsets of a block's sixteen dwords, and their step.
    const __m512i separators = _mm512_broadcast_i32x4(
        _mm_setr_epi8(' ', 0, 0, 0, 0, 0, 0, 0, 0, '\t', '\n', 0, 0, '\r', 0, 0));
    const __m512i lf = _mm512_set1_epi8('\n'), cr_byte = _mm512_set1_epi8('\r');
    const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    const __m512i sixteen = _mm512_set1_epi32(16);
    TokenIndex::Scan scan = index.begin(n);
    std::uint32_t* const starts = index.starts_.data();
    std::uint32_t* const newlines = index.newlines_.data();
    std::size_t tokens = 0, lines = 0;
    for (std::size_t b = 0; b < n; b += 64) {
      const __m512i z = _mm512_loadu_si512(p + b);
      std::uint64_t sep = _mm512_cmpeq_epi8_mask(_mm512_shuffle_epi8(separators, z), z);
      std::uint64_t nl = _mm512_cmpeq_epi8_mask(z, lf);
      std::uint64_t cr = _mm512_cmpeq_epi8_mask(z, cr_byte);
      const std::uint64_t first = scan.block(b, n, sep, nl, cr);
      // Sixteen bytes at a time: their offsets where a token starts, packed to the front and
      // stored whole (the dwords past the count are overwritten next, or never read).
      __m512i at = _mm512_add_epi32(iota, _mm512_set1_epi32(static_cast<int>(b)));
      for (int q = 0; q < 4; ++q, at = _mm512_add_epi32(at, sixteen)) {
        const auto m = static_cast<__mmask16>(first >> (16 * q));
        _mm512_storeu_si512(starts + tokens, _mm512_maskz_compress_epi32(m, at));
        tokens += static_cast<std::size_t>(__builtin_popcount(m));
      }
      for (; nl; nl &= nl - 1)
        newlines[lines++] =
            static_cast<std::uint32_t>(b) + static_cast<std::uint32_t>(__builtin_ctzll(nl));
    }
    index.tokens_ = tokens;
    index.lines_ = lines;
    index.end(scan);
  }
};

void build_avx512(TokenIndex& index, const char* p, std::size_t n) {
  TokenIndexAvx512::build(index, p, n);
}

}  // namespace granpipe::io::lammps
#endif
