// Decimal text to double, fast where that is provably exact (the numbers dumps are made of).
#pragma once

#include <cstdint>

namespace granpipe::io::lammps {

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
  std::uint64_t w = 0;
  int digits = 0, exp10 = 0;
  bool any = false;
  auto digit = [&](char c) {
    if (w == 0 && c == '0') return;  // leading zeros are not significant
    w = w * 10 + static_cast<unsigned>(c - '0');
    ++digits;
  };
  for (; p < end && static_cast<unsigned>(*p - '0') < 10; ++p, any = true) digit(*p);
  if (p < end && *p == '.') {
    for (++p; p < end && static_cast<unsigned>(*p - '0') < 10; ++p, any = true) {
      digit(*p);
      --exp10;
    }
  }
  if (!any || digits > 19) return nullptr;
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
