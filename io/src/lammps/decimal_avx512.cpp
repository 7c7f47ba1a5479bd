#include "decimal_avx512.hpp"

#if GRANPIPE_AVX512_DECIMALS
#include "avx512_target.hpp"

#include <cstdlib>
#include <type_traits>

namespace granpipe::io::lammps::avx512 {

bool available() {
  // libgcc's check includes the operating system's support of the zmm state (XCR0).
  // GRANPIPE_NO_AVX512 (set, not empty) turns the path off: to compare, and for the tests
  // of the baseline path on machines that have it.
  static const bool yes = [] {
    const char* off = std::getenv("GRANPIPE_NO_AVX512");
    return !(off && *off) && __builtin_cpu_supports("avx512f") &&
           __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
           __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("popcnt") &&
           __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
  }();
  return yes;
}

bool vbmi2() {
  static const bool yes = available() && __builtin_cpu_supports("avx512vbmi2");
  return yes;
}

namespace {

// Four tokens sit in the four 16-byte lanes of a zmm register, each from its first byte;
// their byte masks are 64-bit integers whose 16-bit fields are the lanes, so the per-token
// bookkeeping is a handful of integer operations for all four (L: the low bit of each
// field, H: the high bit).
constexpr std::uint64_t L = 0x0001000100010001, H = 0x8000800080008000;

/// Bit 15 of each field of x set where that field is not zero.
inline std::uint64_t nonzero(std::uint64_t x) {
  return (((x & ~H) + ~H) | x) & H;
}

/// Integer tokens of at most 7 bytes, eight at a time, one per 8-byte lane: there the digits
/// are right-aligned by a shift and summed by multiply-adds, with no division, and no value
/// leaves int32. Writes out[q * stride] for the eight tokens at p + s0[o0[0..3]] and
/// p + s1[o1[0..3]]; returns the mask of those not `[-]digits` of at most 7 bytes (bit q),
/// whose out the caller writes again.
template <class T>
GRANPIPE_AVX512 inline unsigned eight_short_integers(const char* p, const std::uint32_t* s0,
                                                     const std::uint32_t* o0,
                                                     const std::uint32_t* s1,
                                                     const std::uint32_t* o1, T* out,
                                                     std::size_t stride) {
  // The 16-byte lanes' bookkeeping with 8-bit fields (L8, H8: their low and high bits).
  constexpr std::uint64_t L8 = 0x0101010101010101, H8 = 0x8080808080808080;
  auto nonzero8 = [](std::uint64_t x) { return (((x & ~H8) + ~H8) | x) & H8; };
  const __m512i separators = _mm512_broadcast_i32x4(
      _mm_setr_epi8(' ', 0, 0, 0, 0, 0, 0, 0, 0, '\t', '\n', 0, 0, '\r', 0, 0));
  const __m512i zero = _mm512_set1_epi8('0'), ten = _mm512_set1_epi8(10);
  auto at = [&](const std::uint32_t* s, const std::uint32_t* o, int q) GRANPIPE_AVX512 {
    return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p + s[o[q]]));
  };
  __m512i z = _mm512_castsi128_si512(_mm_unpacklo_epi64(at(s0, o0, 0), at(s0, o0, 1)));
  z = _mm512_inserti64x2(z, _mm_unpacklo_epi64(at(s0, o0, 2), at(s0, o0, 3)), 1);
  z = _mm512_inserti64x2(z, _mm_unpacklo_epi64(at(s1, o1, 0), at(s1, o1, 1)), 2);
  z = _mm512_inserti64x2(z, _mm_unpacklo_epi64(at(s1, o1, 2), at(s1, o1, 3)), 3);
  const std::uint64_t sep = _mm512_cmpeq_epi8_mask(_mm512_shuffle_epi8(separators, z), z);
  const std::uint64_t digit = _mm512_cmplt_epu8_mask(_mm512_sub_epi8(z, zero), ten);
  const std::uint64_t minuses = _mm512_cmpeq_epi8_mask(z, _mm512_set1_epi8('-'));
  const std::uint64_t e = sep | H8;
  const std::uint64_t inside = ~e & (e - L8);  // the bytes before the first separator
  const std::uint64_t stray = inside & ~(digit | (minuses & L8));  // '-' only first
  const std::uint64_t refused =
      nonzero8(stray) | (H8 & ~(nonzero8(sep) & nonzero8(digit & inside)));

  // The digits ('-' becomes a leading 0) moved up by 8 - length bytes, so that the last is
  // byte 7, then 10 a + b, 100 a + b and 10^4 a + b.
  const __m512i digits = _mm512_maskz_subs_epu8(inside, z, zero);
  const __m512i length =
      _mm512_sad_epu8(_mm512_maskz_mov_epi8(inside, _mm512_set1_epi8(1)), _mm512_setzero_si512());
  const __m512i aligned = _mm512_sllv_epi64(
      digits, _mm512_sub_epi64(_mm512_set1_epi64(64), _mm512_slli_epi64(length, 3)));
  const __m512i fours = _mm512_madd_epi16(_mm512_maddubs_epi16(aligned, _mm512_set1_epi16(0x010A)),
                                          _mm512_set1_epi32(0x00010064));
  __m512i v = _mm512_add_epi64(_mm512_mul_epu32(fours, _mm512_set1_epi64(10000)),
                               _mm512_srli_epi64(fours, 32));
  const __mmask8 negative =
      _mm512_cmpeq_epi64_mask(_mm512_and_si512(z, _mm512_set1_epi64(0xFF)), _mm512_set1_epi64('-'));
  v = _mm512_mask_sub_epi64(v, negative, _mm512_setzero_si512(), v);
  if constexpr (std::is_same_v<T, std::int32_t>) {
    const __m256i eight = _mm512_cvtepi64_epi32(v);
    if (stride == 1) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out), eight);
    } else {
      alignas(32) std::int32_t values[8];
      _mm256_store_si256(reinterpret_cast<__m256i*>(values), eight);
      for (std::size_t q = 0; q < 8; ++q) out[q * stride] = values[q];
    }
  } else {
    if (stride == 1) {
      _mm512_storeu_si512(out, v);
    } else {
      alignas(64) std::int64_t values[8];
      _mm512_store_si512(values, v);
      for (std::size_t q = 0; q < 8; ++q) out[q * stride] = values[q];
    }
  }
  return static_cast<unsigned>(_pext_u64(refused, H8));
}

/// convert() for T = double, std::int64_t or std::int32_t: integers are the tokens without a
/// dot (a "3.0" in an integer column is declined, and its caller accepts it), and an int32
/// out of range is declined (its caller reports it).
template <class T>
GRANPIPE_AVX512 std::size_t convert_all(const char* p, const std::uint32_t* starts,
                                        const TokenPattern& pattern, std::size_t count, T* out,
                                        std::size_t stride, std::uint32_t* declined) {
  constexpr bool kInteger = !std::is_same_v<T, double>;
  // A separator is one of the token index's four: the byte equals its entry in a table
  // indexed by its low nibble (no other byte does: simdjson's classification).
  const __m512i separators = _mm512_broadcast_i32x4(
      _mm_setr_epi8(' ', 0, 0, 0, 0, 0, 0, 0, 0, '\t', '\n', 0, 0, '\r', 0, 0));
  const __m512i zero = _mm512_set1_epi8('0'), ten = _mm512_set1_epi8(10);
  const __m512i dot = _mm512_set1_epi8('.'), minus = _mm512_set1_epi8('-');
  const __m512i ones = _mm512_set1_epi8(1), sign_byte = _mm512_set1_epi8(static_cast<char>(0x80));
  const __m512i by10 = _mm512_set1_epi16(0x010A);       // byte pairs: 10 a + b
  const __m512i by100 = _mm512_set1_epi32(0x00010064);  // word pairs: 100 a + b
  const __m512i by1e4 = _mm512_set1_epi32(0x00012710);  // word pairs: 10^4 a + b
  const __m512i by1e8 = _mm512_set1_epi64(100000000);
  const __m512d pow_lo = _mm512_setr_pd(1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7);
  const __m512d pow_hi = _mm512_setr_pd(1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15);
  const __m512i sign_bit = _mm512_set1_epi64(static_cast<long long>(0x8000000000000000ull));
  const __m512i lane_firsts = _mm512_setr_epi64(0, 2, 4, 6, 0, 2, 4, 6);
  const __m512d int32_max = _mm512_set1_pd(2147483647.0), int32_min = _mm512_set1_pd(-2147483648.0);

  std::size_t n = 0;
  // Values k to k + 3, their tokens at p + s[offset[0..3]].
  auto four = [&](std::size_t k, const std::uint32_t* s,
                  const std::uint32_t* offset) GRANPIPE_AVX512 {
    auto at = [&](std::size_t q) GRANPIPE_AVX512 {
      return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + s[offset[q]]));
    };
    __m512i z = _mm512_castsi128_si512(at(0));
    z = _mm512_inserti32x4(z, at(1), 1);
    z = _mm512_inserti32x4(z, at(2), 2);
    z = _mm512_inserti32x4(z, at(3), 3);
    const std::uint64_t sep = _mm512_cmpeq_epi8_mask(_mm512_shuffle_epi8(separators, z), z);
    const std::uint64_t digit = _mm512_cmplt_epu8_mask(_mm512_sub_epi8(z, zero), ten);
    const std::uint64_t dots = _mm512_cmpeq_epi8_mask(z, dot);
    const std::uint64_t minuses = _mm512_cmpeq_epi8_mask(z, minus);

    // The token: the bytes before its lane's first separator. The bit 15 put in each field
    // keeps the subtraction's borrow inside it; a field that had no separator (a token of
    // 16 bytes or more) is declined below.
    const std::uint64_t e = sep | H;
    const std::uint64_t inside = ~e & (e - L);
    const std::uint64_t dot_in = dots & inside;
    // p: the first dot, else the end. Bytes 0..p move up one (the dot is squeezed out, a
    // zero enters at byte 0), and the digits are then a 16-digit number, its first digit 0,
    // whose last digit is at byte p (no dot) or at the token's last byte (a dot): the value
    // times 10^(15 - p), below 10^15 and so an exact double.
    const std::uint64_t dot_or_end = dot_in | (inside + L);
    const std::uint64_t moved = dot_or_end ^ (dot_or_end - L);  // bytes 0..p
    const std::uint64_t valid = inside | moved;
    const std::uint64_t second_dot = dot_or_end & (dot_or_end - L) & dot_in;
    const std::uint64_t stray = inside & ~(digit | dots | (minuses & L));  // '-' only first
    const std::uint64_t refused = nonzero(second_dot | stray | (kInteger ? dot_in : 0)) |
                                  (H & ~(nonzero(sep) & nonzero(digit & inside)));

    const __m512i merged = _mm512_mask_blend_epi8(moved, z, _mm512_bslli_epi128(z, 1));
    const __m512i digits = _mm512_maskz_subs_epu8(valid, merged, zero);  // '-' becomes 0
    const __m512i pairs = _mm512_maddubs_epi16(digits, by10);
    const __m512i fours = _mm512_madd_epi16(pairs, by100);
    const __m512i eights = _mm512_madd_epi16(_mm512_packus_epi32(fours, fours), by1e4);
    // Lane qword 0: the first eight digits in its low half, the last eight in its high.
    const __m512i w =
        _mm512_add_epi64(_mm512_mul_epu32(eights, by1e8), _mm512_srli_epi64(eights, 32));
    // Per lane: 15 - p (the bytes after p, counted) plus 128 for a sign, in both qwords.
    const __m512i marks =
        _mm512_mask_mov_epi8(_mm512_maskz_mov_epi8(~moved, ones), minuses & L, sign_byte);
    __m512i tally = _mm512_sad_epu8(marks, _mm512_setzero_si512());
    tally = _mm512_add_epi64(tally, _mm512_shuffle_epi32(tally, _MM_PERM_BADC));
    // One IEEE division by an exact power of ten rounds the exact value once (Clinger).
    const __m512d scale = _mm512_permutex2var_pd(pow_lo, tally, pow_hi);  // index: low 4 bits
    const __m512d v = _mm512_castsi512_pd(_mm512_ternarylogic_epi64(
        _mm512_castpd_si512(_mm512_div_pd(_mm512_cvtepu64_pd(w), scale)),
        _mm512_slli_epi64(tally, 56), sign_bit, 0xF8));  // a | (b & c): the sign
    // The four values, lane qword 0 each, to the low 256 bits.
    const __m512i firsts = _mm512_permutexvar_epi64(
        lane_firsts, kInteger ? _mm512_cvttpd_epi64(v) : _mm512_castpd_si512(v));
    std::uint32_t range = 0;  // bit 2q: lane q outside int32
    T* o = out + k * stride;
    if constexpr (std::is_same_v<T, std::int32_t>) {
      range = _mm512_cmp_pd_mask(v, int32_max, _CMP_GT_OQ) |
              _mm512_cmp_pd_mask(v, int32_min, _CMP_LT_OQ);
      const __m128i four = _mm256_cvtepi64_epi32(_mm512_castsi512_si256(firsts));
      if (stride == 1) {
        _mm_storeu_si128(reinterpret_cast<__m128i*>(o), four);
      } else {
        o[0] = _mm_extract_epi32(four, 0);
        o[stride] = _mm_extract_epi32(four, 1);
        o[2 * stride] = _mm_extract_epi32(four, 2);
        o[3 * stride] = _mm_extract_epi32(four, 3);
      }
    } else {
      const __m256i four = _mm512_castsi512_si256(firsts);
      if (stride == 1) {
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(o), four);
      } else {
        const __m128i lo = _mm256_castsi256_si128(four), hi = _mm256_extracti128_si256(four, 1);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(o), lo);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(o + stride), _mm_unpackhi_epi64(lo, lo));
        _mm_storel_epi64(reinterpret_cast<__m128i*>(o + 2 * stride), hi);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(o + 3 * stride), _mm_unpackhi_epi64(hi, hi));
      }
    }
    if (refused | range) [[unlikely]] {
      for (unsigned q = 0; q < 4; ++q)
        if (((refused >> (16 * q)) & 0x8000) || ((range >> (2 * q)) & 1))
          declined[n++] = static_cast<std::uint32_t>(k + q);
    }
  };

  // The values four by four, their tokens by the pattern's thirds of a block of twelve.
  const std::uint32_t* s = starts;  // of the current block
  std::size_t third = 0, k = 0;
  auto next = [&] {
    if (++third == 3) {
      third = 0;
      s += pattern.block;
    }
  };
  if constexpr (kInteger) {
    // Eight at a time; a half with a token that path refuses goes four at a time below.
    for (; k + 8 <= count; k += 8) {
      const std::uint32_t *s0 = s, *o0 = pattern.offset + 4 * third;
      next();
      const std::uint32_t *s1 = s, *o1 = pattern.offset + 4 * third;
      next();
      const unsigned refused = eight_short_integers(p, s0, o0, s1, o1, out + k * stride, stride);
      if (refused & 0x0F) four(k, s0, o0);
      if (refused & 0xF0) four(k + 4, s1, o1);
    }
  }
  for (; k + 4 <= count; k += 4) {
    four(k, s, pattern.offset + 4 * third);
    next();
  }
  for (; k < count; ++k) declined[n++] = static_cast<std::uint32_t>(k);  // fewer than four
  return n;
}

}  // namespace

std::size_t convert(const char* p, const std::uint32_t* starts, const TokenPattern& pattern,
                    std::size_t count, double* out, std::size_t stride, std::uint32_t* declined) {
  return convert_all(p, starts, pattern, count, out, stride, declined);
}
std::size_t convert(const char* p, const std::uint32_t* starts, const TokenPattern& pattern,
                    std::size_t count, std::int64_t* out, std::size_t stride,
                    std::uint32_t* declined) {
  return convert_all(p, starts, pattern, count, out, stride, declined);
}
std::size_t convert(const char* p, const std::uint32_t* starts, const TokenPattern& pattern,
                    std::size_t count, std::int32_t* out, std::size_t stride,
                    std::uint32_t* declined) {
  return convert_all(p, starts, pattern, count, out, stride, declined);
}

}  // namespace granpipe::io::lammps::avx512
#endif
