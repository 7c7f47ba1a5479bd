// Decimal text to double, fast where that is provably exact (the numbers dumps are made of).
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace granpipe::io::lammps {

/// Whether p[0..8) are all digits, and if so their value (SWAR, as in fast_float).
inline bool eight_digits(const char* p, std::uint64_t& value) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap64(v);
  if ((((v & 0xF0F0F0F0F0F0F0F0) | (((v + 0x0606060606060606) & 0xF0F0F0F0F0F0F0F0) >> 4)) !=
       0x3333333333333333))
    return false;
  v = (v & 0x0F0F0F0F0F0F0F0F) * 2561 >> 8;
  v = (v & 0x00FF00FF00FF00FF) * 6553601 >> 16;
  value = (v & 0x0000FFFF0000FFFF) * 42949672960001 >> 32;
  return true;
}

/// Clinger's fast path: a decimal of at most 19 significant digits whose value is
/// w * 10^e with w < 2^53 and |e| <= 22 is exactly w and 10^|e| as doubles, so one IEEE
/// multiplication or division rounds it correctly, the same double as from_chars gives.
/// Returns the end of the number, or nullptr when the text is not such a decimal (inf, nan,
/// hex, too many digits, a large exponent): the caller then uses from_chars.
inline const char* fast_double(const char* p, const char* end, double& out) {
  static constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                      1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const bool neg = p < end && *p == '-';
  if (neg) ++p;
  auto is_digit = [](char c) { return static_cast<unsigned char>(c - '0') < 10; };
  // Every digit goes into w (it may wrap; then the count below declines the number).
  std::uint64_t w = 0;
  const char* const first = p;
  for (; p < end && is_digit(*p); ++p) w = w * 10 + static_cast<unsigned>(*p - '0');
  std::ptrdiff_t count = p - first;
  int exp10 = 0;
  if (p < end && *p == '.') {
    const char* const frac = ++p;
    // Eight digits at a time (full-precision dumps have 15 or more after the point).
    for (std::uint64_t v; end - p >= 8 && eight_digits(p, v); p += 8) w = w * 100000000 + v;
    for (; p < end && is_digit(*p); ++p) w = w * 10 + static_cast<unsigned>(*p - '0');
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

}  // namespace granpipe::io::lammps
