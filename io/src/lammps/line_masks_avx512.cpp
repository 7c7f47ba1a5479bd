#include "line_masks.hpp"

#if GRANPIPE_AVX512_DECIMALS
#include "avx512_target.hpp"

namespace granpipe::io::lammps {

namespace {

GRANPIPE_AVX512 void masks(const char* p, std::size_t blocks, LineMasks& out) {
  const __m512i lf = _mm512_set1_epi8('\n'), zero = _mm512_set1_epi8('0');
  const __m512i ten = _mm512_set1_epi8(10), minus = _mm512_set1_epi8('-');
  for (std::size_t i = 0; i < blocks; ++i, p += 64) {
    const std::uint64_t nl = _mm512_cmpeq_epi8_mask(_mm512_loadu_si512(p), lf);
    out.newlines[i] = nl;
    out.counts[i] = static_cast<std::uint8_t>(__builtin_popcountll(nl));
    const __m512i next = _mm512_loadu_si512(p + 1);
    // A digit: the byte minus '0', unsigned, below 10.
    out.starts[i] = _mm512_cmplt_epu8_mask(_mm512_sub_epi8(next, zero), ten) |
                    _mm512_cmpeq_epi8_mask(next, minus);
  }
}

}  // namespace

void line_masks_avx512(const char* p, std::size_t blocks, LineMasks& out) {
  masks(p, blocks, out);
}

}  // namespace granpipe::io::lammps
#endif
