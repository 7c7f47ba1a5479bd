// Numbers as text for what the report module writes (gnuplot data, VTU, HTML).
#pragma once

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

namespace granpipe::report {

/// The shortest text that reads back as the same double; "NaN" for non-finite values (what
/// gnuplot skips and VTK reads).
inline std::string shortest(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// `digits` significant digits (%g), for a person to read.
inline std::string significant(double v, int digits) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace granpipe::report
