#include "dump_frame.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <set>

#include "decimal.hpp"
#include "granpipe/error.hpp"

namespace granpipe::io::lammps {

namespace {

struct Lines {
  std::string_view s;
  std::size_t pos = 0;
  std::int64_t line = 0;  // line number of the last line returned
  bool next(std::size_t& begin, std::size_t& len) {
    if (pos >= s.size()) return false;
    const std::size_t nl = s.find('\n', pos);
    begin = pos;
    len = (nl == std::string_view::npos ? s.size() : nl) - pos;
    if (len && s[begin + len - 1] == '\r') --len;  // CRLF
    pos = nl == std::string_view::npos ? s.size() : nl + 1;
    ++line;
    return true;
  }
};

std::vector<std::string> split(const char* p, std::size_t n) {
  std::vector<std::string> out;
  std::size_t k = 0;
  while (k < n) {
    while (k < n && (p[k] == ' ' || p[k] == '\t')) ++k;
    const std::size_t b = k;
    while (k < n && p[k] != ' ' && p[k] != '\t') ++k;
    if (k > b) out.emplace_back(p + b, k - b);
  }
  return out;
}

bool blank_or_comment(const char* p, std::size_t n) {
  std::size_t k = 0;
  while (k < n && (p[k] == ' ' || p[k] == '\t')) ++k;
  return k == n || p[k] == '#';
}

[[noreturn]] void fail(const FrameOrigin& at, std::int64_t line, std::uint64_t byte,
                       const std::string& what) {
  throw FileIOError(at.path, what + " (byte " + std::to_string(byte) + ")", line, at.frame);
}

double to_double(const std::string& t, const FrameOrigin& at, std::int64_t line, std::uint64_t byte,
                 const char* what) {
  double v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size())
    fail(at, line, byte, std::string("expected a number for ") + what + ", got '" + t + "'");
  return v;
}

/// Significant digits of a decimal token ("1.234e-05" -> 4, "0.00120" -> 3).
int significant_digits(const char* p, const char* end) {
  int digits = 0, pending_zeros = 0;
  bool started = false;
  for (; p < end && *p != 'e' && *p != 'E'; ++p) {
    if (*p < '0' || *p > '9') continue;
    if (*p == '0') {
      if (started) ++pending_zeros;
      continue;
    }
    started = true;
    digits += pending_zeros + 1;
    pending_zeros = 0;
  }
  return digits;
}

}  // namespace

DumpHeader parse_header(std::string_view text, const FrameOrigin& at) {
  DumpHeader h;
  Lines in{text};
  std::size_t b = 0, n = 0;
  auto line_no = [&] { return at.line + in.line - 1; };
  auto byte_of = [&](std::size_t begin) { return at.offset + begin; };
  auto value_line = [&](const char* item) -> std::string {
    while (in.next(b, n))
      if (!blank_or_comment(text.data() + b, n)) return std::string(text.data() + b, n);
    fail(at, line_no(), byte_of(text.size()), std::string("header ends after ") + item);
  };
  bool have_box = false, have_step = false, have_rows = false;
  while (in.next(b, n)) {
    const char* p = text.data() + b;
    if (blank_or_comment(p, n)) continue;
    const std::string line(p, n);
    if (line.rfind("ITEM: TIMESTEP", 0) == 0) {
      const std::string v = value_line("ITEM: TIMESTEP");
      const auto t = split(v.data(), v.size());
      const auto r = t.empty() ? std::from_chars_result{nullptr, std::errc::invalid_argument}
                               : std::from_chars(t[0].data(), t[0].data() + t[0].size(), h.step);
      if (r.ec != std::errc())
        fail(at, line_no(), byte_of(b), "expected a timestep, got '" + v + "'");
      have_step = true;
    } else if (line.rfind("ITEM: TIME", 0) == 0) {
      const std::string v = value_line("ITEM: TIME");
      h.time = to_double(split(v.data(), v.size()).empty() ? v : split(v.data(), v.size())[0], at,
                         line_no(), byte_of(b), "ITEM: TIME");
    } else if (line.rfind("ITEM: UNITS", 0) == 0) {
      h.units = value_line("ITEM: UNITS");
    } else if (line.rfind("ITEM: NUMBER OF", 0) == 0) {
      const std::string v = value_line("ITEM: NUMBER OF ...");
      const auto t = split(v.data(), v.size());
      const auto r = t.empty() ? std::from_chars_result{nullptr, std::errc::invalid_argument}
                               : std::from_chars(t[0].data(), t[0].data() + t[0].size(), h.rows);
      if (r.ec != std::errc() || h.rows < 0)
        fail(at, line_no(), byte_of(b), "expected a row count, got '" + v + "'");
      have_rows = true;
    } else if (line.rfind("ITEM: BOX BOUNDS", 0) == 0) {
      const auto words = split(p + 16, n - 16);
      DumpBox& box = h.box;
      std::vector<std::string> flags;
      bool tilt = false, abc = false;
      for (const auto& w : words) {
        if (w == "xy" || w == "xz" || w == "yz")
          tilt = true;
        else if (w == "abc")
          abc = true;
        else if (w == "origin") {
        } else if (w.size() == 2 && std::string("pfsm").find(w[0]) != std::string::npos &&
                   std::string("pfsm").find(w[1]) != std::string::npos)
          flags.push_back(w);
        else
          fail(at, line_no(), byte_of(b), "unknown word '" + w + "' in '" + line + "'");
      }
      box.has_flags = !flags.empty();
      if (box.has_flags && flags.size() != 3)
        fail(at, line_no(), byte_of(b), "expected 3 boundary flags in '" + line + "'");
      for (int a = 0; a < 3; ++a) box.periodic[a] = !box.has_flags || flags[a] == "pp";
      double v[3][4] = {};
      const int want = abc ? 4 : tilt ? 3 : 2;
      for (int a = 0; a < 3; ++a) {
        const std::string l = value_line("ITEM: BOX BOUNDS");
        const auto t = split(l.data(), l.size());
        if (static_cast<int>(t.size()) < want)
          fail(at, line_no(), byte_of(b),
               "box line " + std::to_string(a + 1) + " needs " + std::to_string(want) +
                   " numbers, got '" + l + "'");
        for (int k = 0; k < want; ++k) {
          v[a][k] = to_double(t[k], at, line_no(), byte_of(b), "a box bound");
          h.box_digits =
              std::max(h.box_digits, significant_digits(t[k].data(), t[k].data() + t[k].size()));
          if (!std::isfinite(v[a][k]))
            fail(at, line_no(), byte_of(b), "box bound is not finite: '" + l + "'");
        }
      }
      box.h.setZero();
      if (abc) {
        // General triclinic: rows are (a_x a_y a_z origin_x), (b..., origin_y), (c..., origin_z).
        for (int a = 0; a < 3; ++a) {
          for (int q = 0; q < 3; ++q) box.h(q, a) = v[a][q];
          box.origin[a] = v[a][3];
        }
        box.triclinic = box.general = true;
      } else if (tilt) {
        // Restricted triclinic: the lines hold the bounding box and the tilts (LAMMPS
        // Howto triclinic): xlo = xlo_bound - min(0, xy, xz, xy+xz), and so on.
        const double xy = v[0][2], xz = v[1][2], yz = v[2][2];
        const double xlo = v[0][0] - std::min({0.0, xy, xz, xy + xz});
        const double xhi = v[0][1] - std::max({0.0, xy, xz, xy + xz});
        const double ylo = v[1][0] - std::min(0.0, yz), yhi = v[1][1] - std::max(0.0, yz);
        box.h << xhi - xlo, xy, xz, 0, yhi - ylo, yz, 0, 0, v[2][1] - v[2][0];
        box.origin = Eigen::Vector3d(xlo, ylo, v[2][0]);
        box.triclinic = true;
      } else {
        for (int a = 0; a < 3; ++a) {
          box.h(a, a) = v[a][1] - v[a][0];
          box.origin[a] = v[a][0];
        }
      }
      have_box = true;
    } else if (line.rfind("ITEM: ATOMS", 0) == 0 || line.rfind("ITEM: ENTRIES", 0) == 0) {
      const std::size_t skip = line.rfind("ITEM: ATOMS", 0) == 0 ? 11 : 13;
      h.columns = split(p + skip, n - skip);
      if (!have_step || !have_rows)
        fail(at, line_no(), byte_of(b),
             "'" + line.substr(0, 20) + "' comes before ITEM: TIMESTEP / NUMBER OF");
      if (h.columns.empty()) fail(at, line_no(), byte_of(b), "'" + line + "' names no columns");
      std::set<std::string> seen;
      for (const auto& c : h.columns)
        if (!seen.insert(c).second)
          fail(at, line_no(), byte_of(b), "column '" + c + "' appears twice");
      h.data_offset = in.pos;
      h.data_line = line_no() + 1;
      if (!have_box) h.box.has_flags = false;
      return h;
    } else if (line.rfind("ITEM:", 0) == 0) {
      continue;  // an item granpipe does not use
    } else {
      fail(at, line_no(), byte_of(b), "expected an 'ITEM:' line, got '" + line.substr(0, 60) + "'");
    }
  }
  fail(at, line_no(), byte_of(text.size()), "frame has no ITEM: ATOMS / ITEM: ENTRIES line");
}

namespace {

bool is_space(char c) {
  return c == ' ' || c == '\t';
}

bool ends_token(const char* p, const char* end) {
  return p == end || *p == ' ' || *p == '\t' || *p == '\n' || *p == '\r';
}

}  // namespace

void parse_rows(std::string_view text, const DumpHeader& h, const FrameOrigin& at,
                std::span<const ColumnSink> sinks) {
  const std::size_t ncols = h.columns.size();
  if (sinks.size() != ncols)
    throw InternalError("parse_rows: " + std::to_string(sinks.size()) + " sinks for " +
                        std::to_string(ncols) + " columns");
  const char* const begin = text.data();
  const char* const end = begin + text.size();
  const char* p = begin + h.data_offset;
  std::int64_t line = h.data_line - 1;
  const char* line_start = p;
  auto here = [&] { return at.offset + static_cast<std::uint64_t>(line_start - begin); };
  // The token starting at tb, for messages.
  auto token = [&](const char* tb) {
    const char* te = tb;
    while (!ends_token(te, end)) ++te;
    return std::string(tb, te);
  };
  auto count_error = [&](std::size_t got) {
    fail(at, line, here(),
         "line has " +
             std::string(got > ncols ? "more than " + std::to_string(ncols) : std::to_string(got)) +
             " values, the header names " + std::to_string(ncols) + " columns");
  };
  // One pass over the bytes: each number is converted where it starts and from_chars finds its
  // end, so a line is not scanned once for its end and again for its tokens.
  for (std::int64_t row = 0; row < h.rows;) {
    if (p >= end)
      fail(at, line + 1, at.offset + (p - begin),
           "expected " + std::to_string(h.rows) + " data lines, the frame ends after " +
               std::to_string(row));
    ++line;
    line_start = p;
    while (p < end && is_space(*p)) ++p;
    if (p == end || *p == '\n' || *p == '\r' || *p == '#') {  // blank or comment line
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', end - p));
      p = nl ? nl + 1 : end;
      continue;
    }
    for (std::size_t c = 0; c < ncols; ++c) {
      while (p < end && is_space(*p)) ++p;
      if (ends_token(p, end)) count_error(c);  // end of the line
      const ColumnSink& s = sinks[c];
      const char* tb = p;
      if (s.kind == ColumnSink::Kind::kSkip) {
        while (!ends_token(p, end)) ++p;
      } else if (s.kind == ColumnSink::Kind::kF64) {
        double v;
        std::from_chars_result r{fast_double(tb, end, v), std::errc()};
        if (!r.ptr) r = std::from_chars(tb, end, v);
        if (r.ec != std::errc() || !ends_token(r.ptr, end))
          fail(at, line, here(),
               "column '" + h.columns[c] + "': expected a number, got '" + token(tb) + "'");
        if (s.finite && !std::isfinite(v))
          fail(at, line, here(),
               "column '" + h.columns[c] + "' is not finite ('" + token(tb) + "')");
        static_cast<double*>(s.base)[row * s.stride] = v;
        if (s.digits && row < 64)  // a sample is enough to tell %g output
          *s.digits = std::max(*s.digits, significant_digits(tb, r.ptr));
        p = r.ptr;
      } else {
        std::int64_t v;
        std::from_chars_result r{fast_int(tb, end, v), std::errc()};
        if (!r.ptr) r = std::from_chars(tb, end, v);
        if (r.ec != std::errc() || !ends_token(r.ptr, end)) {
          // Some writers print integer columns as floats ("3.0"): accept exact integers.
          double dv;
          const auto rd = std::from_chars(tb, end, dv);
          if (rd.ec != std::errc() || !ends_token(rd.ptr, end) || dv != std::floor(dv) ||
              std::abs(dv) > 9.007199254740992e15)
            fail(at, line, here(),
                 "column '" + h.columns[c] + "': expected an integer, got '" + token(tb) + "'");
          v = static_cast<std::int64_t>(dv);
          r.ptr = rd.ptr;
        }
        if (s.kind == ColumnSink::Kind::kI64) {
          static_cast<std::int64_t*>(s.base)[row * s.stride] = v;
        } else {
          if (v < INT32_MIN || v > INT32_MAX)
            fail(at, line, here(),
                 "column '" + h.columns[c] + "': " + token(tb) + " does not fit 32 bits");
          static_cast<std::int32_t*>(s.base)[row * s.stride] = static_cast<std::int32_t>(v);
        }
        p = r.ptr;
      }
    }
    while (p < end && (is_space(*p) || *p == '\r')) ++p;
    if (p < end && *p != '\n') count_error(ncols + 1);
    if (p < end) ++p;
    ++row;
  }
}

DumpData parse_data(std::string_view text, const DumpHeader& h, const FrameOrigin& at,
                    const std::vector<std::size_t>& float_cols,
                    const std::vector<std::size_t>& int_cols,
                    const std::vector<std::size_t>& finite_cols) {
  DumpData d;
  std::vector<ColumnSink> sinks(h.columns.size());
  for (auto c : float_cols) {
    auto& v = d.values[c];
    v.resize(h.rows);
    sinks[c].kind = ColumnSink::Kind::kF64;
    sinks[c].base = v.data();
    sinks[c].digits = &d.digits[c];
  }
  for (auto c : int_cols) {
    auto& v = d.ints[c];
    v.resize(h.rows);
    sinks[c].kind = ColumnSink::Kind::kI64;
    sinks[c].base = v.data();
  }
  for (auto c : finite_cols) sinks[c].finite = true;
  parse_rows(text, h, at, sinks);
  return d;
}

}  // namespace granpipe::io::lammps
