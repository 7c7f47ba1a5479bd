// Decimal text to double, fast where that is provably exact (the numbers dumps are made of).
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#define GRANPIPE_DELIMITED_DECIMALS 1  // x86-64: little-endian, with SSE2
#endif

namespace granpipe::io::lammps {

/// Powers of ten exactly representable: as doubles up to 10^22, as integers up to 10^16.
inline constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                    1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                    1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
inline constexpr std::uint64_t kScale[] = {1,
                                           10,
                                           100,
                                           1000,
                                           10000,
                                           100000,
                                           1000000,
                                           10000000,
                                           100000000,
                                           1000000000,
                                           10000000000,
                                           100000000000,
                                           1000000000000,
                                           10000000000000,
                                           100000000000000,
                                           1000000000000000,
                                           10000000000000000};

/// The value of the eight ASCII bytes of v (first character lowest), digits known.
inline std::uint64_t swar_value(std::uint64_t v) {
  v = (v & 0x0F0F0F0F0F0F0F0F) * 2561 >> 8;
  v = (v & 0x00FF00FF00FF00FF) * 6553601 >> 16;
  return (v & 0x0000FFFF0000FFFF) * 42949672960001 >> 32;
}

/// The run of digits at p (at most 8, and p must have 8 readable bytes): returns its length
/// and puts its value in `value`. Bytes after the run are not interpreted.
inline int digit_run(const char* p, std::uint64_t& value) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap64(v);
  // A byte is a digit when its high nibble is 3 and adding 6 keeps it so. A carry out of a
  // byte >= 0xFA can only corrupt the bytes after it, which is after the run's end.
  const std::uint64_t bad = ((v & 0xF0F0F0F0F0F0F0F0) ^ 0x3030303030303030) |
                            (((v + 0x0606060606060606) & 0xF0F0F0F0F0F0F0F0) ^ 0x3030303030303030);
  const int n = bad ? std::countr_zero(bad) / 8 : 8;
  value = n ? swar_value(v << (8 * (8 - n))) : 0;  // shifted-in zero bytes read as digit 0
  return n;
}

/// Digits at p into w (w = w * 10^n + run), n returned; by eight where 8 bytes are readable.
inline const char* digits(const char* p, const char* end, std::uint64_t& w) {
  while (end - p >= 8) {
    std::uint64_t v;
    const int n = digit_run(p, v);
    w = w * kScale[n] + v;
    p += n;
    if (n < 8) return p;
  }
  for (; p < end && static_cast<unsigned char>(*p - '0') < 10; ++p)
    w = w * 10 + static_cast<unsigned>(*p - '0');
  return p;
}

/// An integer of at most 18 digits (what ids, types and image flags are); nullptr when the
/// text is not one, and the caller then uses from_chars (which also reports the error).
inline const char* fast_int(const char* p, const char* end, std::int64_t& out) {
  const bool neg = p < end && *p == '-';
  if (neg) ++p;
  std::uint64_t w = 0;
  const char* const first = p;
  p = digits(p, end, w);
  if (p == first || p - first > 18) return nullptr;
  out = neg ? -static_cast<std::int64_t>(w) : static_cast<std::int64_t>(w);
  return p;
}

/// Clinger's fast path: a decimal of at most 19 significant digits whose value is
/// w * 10^e with w < 2^53 and |e| <= 22 is exactly w and 10^|e| as doubles, so one IEEE
/// multiplication or division rounds it correctly, the same double as from_chars gives.
/// Returns the end of the number, or nullptr when the text is not such a decimal (inf, nan,
/// hex, too many digits, a large exponent): the caller then uses from_chars.
inline const char* fast_double(const char* p, const char* end, double& out) {
  const bool neg = p < end && *p == '-';
  if (neg) ++p;
  // Every digit goes into w (it may wrap; then the count below declines the number). Runs
  // of digits are read up to eight at a time (SWAR), the integer part and the fraction alike.
  std::uint64_t w = 0;
  const char* const first = p;
  p = digits(p, end, w);
  std::ptrdiff_t count = p - first;
  int exp10 = 0;
  if (p < end && *p == '.') {
    const char* const frac = ++p;
    p = digits(p, end, w);
    exp10 = -static_cast<int>(p - frac);
    count += p - frac;
  }
  if (count == 0) return nullptr;
  if (count > 19) {  // leading zeros ("0.000123") are not significant digits
    for (const char* z = first; z < p && (*z == '0' || *z == '.'); ++z) count -= *z == '0';
    if (count > 19) return nullptr;
  }
  if (p < end && (*p == 'e' || *p == 'E')) {
    ++p;
    const bool eneg = p < end && *p == '-';
    if (p < end && (*p == '-' || *p == '+')) ++p;
    int e = 0;
    const char* e0 = p;
    for (; p < end && static_cast<unsigned>(*p - '0') < 10 && e < 10000; ++p)
      e = e * 10 + (*p - '0');
    if (p == e0 || (p < end && static_cast<unsigned>(*p - '0') < 10)) return nullptr;
    exp10 += eneg ? -e : e;
  }
  if (w > (std::uint64_t{1} << 53) || exp10 < -22 || exp10 > 22) return nullptr;
  double v = static_cast<double>(w);
  v = exp10 < 0 ? v / kPow10[-exp10] : v * kPow10[exp10];
  out = neg ? -v : v;
  return p;
}

#if GRANPIPE_DELIMITED_DECIMALS
// Tokens whose extent the token index already found (token_index.hpp). Knowing the length,
// a number is converted without scanning for its end, so the conversions of consecutive
// tokens do not wait on each other: the scan-as-you-go path above is one long chain of
// dependent loads and bit counts per number, and that chain, not the arithmetic, was the
// parser's cost.

namespace detail {

/// The value of the k <= 8 digits at p (8 readable bytes): the bytes after them are shifted
/// out, and zero bytes shifted in read as leading zeros.
inline std::uint64_t leading_digits(const char* p, unsigned k) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return k ? swar_value(v << (64 - 8 * k)) : 0;  // a shift by 64 would be a shift by 0
}

/// The value of the k <= 16 digits at p (16 readable bytes).
inline std::uint64_t digits_value(const char* p, unsigned k) {
  return k <= 8 ? leading_digits(p, k)
                : leading_digits(p, 8) * kScale[k - 8] + leading_digits(p + 8, k - 8);
}

/// The digits of the mantissa at t, its dot (at byte `dot`; dot == m when there is none)
/// squeezed out, read as the 16-digit number 0 d1 d2 ... d15: the value times
/// 10^(16 - used), where used = the digits + 1. Below 10^15, so exact as a double. Bytes to
/// digits, then pairs, fours and eights by multiply-adds (SSE2 has no byte multiply-add):
/// 14% fewer instructions per number than two eight-byte SWAR reads, and no branch.
inline std::uint64_t scaled_mantissa(const char* t, unsigned dot, unsigned used) {
  const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(t));
  const __m128i at = _mm_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  // Bytes before the dot move up one place; a zero byte enters at the front.
  const __m128i after_dot = _mm_cmpgt_epi8(at, _mm_set1_epi8(static_cast<char>(dot)));
  const __m128i merged =
      _mm_or_si128(_mm_and_si128(after_dot, b), _mm_andnot_si128(after_dot, _mm_slli_si128(b, 1)));
  const __m128i digits =
      _mm_and_si128(_mm_subs_epu8(merged, _mm_set1_epi8('0')),  // the zero byte stays 0
                    _mm_cmplt_epi8(at, _mm_set1_epi8(static_cast<char>(used))));
  const __m128i zero = _mm_setzero_si128();
  const __m128i tens = _mm_setr_epi16(10, 1, 10, 1, 10, 1, 10, 1);
  const __m128i pairs = _mm_packs_epi32(_mm_madd_epi16(_mm_unpacklo_epi8(digits, zero), tens),
                                        _mm_madd_epi16(_mm_unpackhi_epi8(digits, zero), tens));
  const __m128i fours = _mm_madd_epi16(pairs, _mm_setr_epi16(100, 1, 100, 1, 100, 1, 100, 1));
  const __m128i eights = _mm_madd_epi16(_mm_packs_epi32(fours, fours),
                                        _mm_setr_epi16(10000, 1, 10000, 1, 10000, 1, 10000, 1));
  const auto two = static_cast<std::uint64_t>(_mm_cvtsi128_si64(eights));
  return (two & 0xFFFFFFFF) * 100000000 + (two >> 32);
}

/// Bit i set where t[i] (i < 16) is a digit, and where it is a dot.
inline void digit_dot_masks(const char* t, unsigned& digit, unsigned& dot) {
  const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(t));
  const __m128i ge0 = _mm_cmpgt_epi8(b, _mm_set1_epi8('0' - 1));
  const __m128i le9 = _mm_cmplt_epi8(b, _mm_set1_epi8('9' + 1));
  digit = static_cast<unsigned>(_mm_movemask_epi8(_mm_and_si128(ge0, le9)));
  dot = static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(b, _mm_set1_epi8('.'))));
}

/// v with the sign of neg, without a branch (signs are random in dumps, so a branch on
/// them mispredicts every other number).
inline double with_sign(double v, bool neg) {
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(v) |
                               (static_cast<std::uint64_t>(neg) << 63));
}

}  // namespace detail

/// A token after its sign: 1 to 16 bytes at t, with the masks of its digits and dots.
struct Unsigned {
  const char* t;
  unsigned len, digit, dot;
  bool neg;
};
inline bool unsigned_part(const char* t, std::size_t len, Unsigned& u) {
  u.neg = *t == '-';
  u.t = t + u.neg;
  len -= u.neg;
  if (len == 0 || len > 16) return false;
  u.len = static_cast<unsigned>(len);
  detail::digit_dot_masks(u.t, u.digit, u.dot);
  return true;
}

/// The token [t, t + len) as a double, the very double fast_double and from_chars give, by
/// the same exact fast path (Clinger's: an exact integer below 2^53 and an exact power of
/// ten, one rounding): at most 16 bytes after the sign, so at most 15 digits. Needs 32 readable
/// bytes at t, whatever len. false: not such a decimal (the caller then uses fast_double and
/// from_chars, which decide and report).
inline bool delimited_double(const char* t, std::size_t len, double& out) {
  Unsigned u;
  if (!unsigned_part(t, len, u)) return false;
  t = u.t;
  len = u.len;
  const unsigned dot = u.dot, inside = (1u << len) - 1;
  const unsigned other = ~(u.digit | dot) & inside;
  const unsigned m = other ? static_cast<unsigned>(std::countr_zero(other)) : len;  // mantissa
  int exp10 = 0;
  if (other) {  // an exponent: e or E, a sign or none, one to three digits, nothing else
    if ((t[m] | 0x20) != 'e') return false;
    const char* e = t + m + 1;
    const char* const ee = t + len;
    const bool eneg = e < ee && *e == '-';
    if (e < ee && (*e == '-' || *e == '+')) ++e;
    if (e == ee || ee - e > 3) return false;
    for (; e < ee; ++e) {
      const unsigned d = static_cast<unsigned char>(*e) - '0';
      if (d > 9) return false;
      exp10 = exp10 * 10 + static_cast<int>(d);
    }
    if (eneg) exp10 = -exp10;
  }
  const unsigned dots = dot & ((1u << m) - 1);
  if (dots & (dots - 1)) return false;  // two dots
  const unsigned dp = dots ? static_cast<unsigned>(std::countr_zero(dots)) : m;
  const unsigned nd = m - (dots != 0);  // digits
  if (nd == 0 || nd > 15) return false;
  std::uint64_t w = detail::scaled_mantissa(t, dp, nd + 1);  // value * 10^(15 - nd)
  exp10 -= static_cast<int>(m - dp - (dots != 0)) + static_cast<int>(15 - nd);
  if (exp10 < -22) {  // a short mantissa, a large negative exponent: take the scale back out
    w /= kScale[15 - nd];
    exp10 += static_cast<int>(15 - nd);
    if (exp10 < -22) return false;
  }
  if (exp10 > 22) return false;
  double v = static_cast<double>(w);
  v = exp10 < 0 ? v / kPow10[-exp10] : v * kPow10[exp10];
  out = detail::with_sign(v, u.neg);
  return true;
}

/// The token [t, t + len) as an integer of at most 16 digits. Needs 32 readable bytes at t.
/// false: not such an integer (the caller then decides, accepting "3.0" or reporting).
inline bool delimited_int(const char* t, std::size_t len, std::int64_t& out) {
  Unsigned u;
  if (!unsigned_part(t, len, u)) return false;
  const unsigned inside = (1u << u.len) - 1;
  if ((u.digit & inside) != inside) return false;
  const auto w = static_cast<std::int64_t>(detail::digits_value(u.t, u.len));
  out = u.neg ? -w : w;
  return true;
}
#endif  // GRANPIPE_DELIMITED_DECIMALS

}  // namespace granpipe::io::lammps
