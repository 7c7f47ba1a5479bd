#include "dump_frame.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <set>

#include "granpipe/error.hpp"

namespace granpipe::io::lammps {

namespace {

struct Lines {
  const std::string& s;
  std::size_t pos = 0;
  std::int64_t line = 0;  // line number of the last line returned
  bool next(std::size_t& begin, std::size_t& len) {
    if (pos >= s.size()) return false;
    const std::size_t nl = s.find('\n', pos);
    begin = pos;
    len = (nl == std::string::npos ? s.size() : nl) - pos;
    if (len && s[begin + len - 1] == '\r') --len;  // CRLF
    pos = nl == std::string::npos ? s.size() : nl + 1;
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

DumpHeader parse_header(const std::string& text, const FrameOrigin& at) {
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

DumpData parse_data(const std::string& text, const DumpHeader& h, const FrameOrigin& at,
                    const std::vector<std::size_t>& float_cols,
                    const std::vector<std::size_t>& int_cols,
                    const std::vector<std::size_t>& finite_cols) {
  DumpData d;
  parse_data(text, h, at, float_cols, int_cols, finite_cols, d);
  return d;
}

void parse_data(const std::string& text, const DumpHeader& h, const FrameOrigin& at,
                const std::vector<std::size_t>& float_cols,
                const std::vector<std::size_t>& int_cols,
                const std::vector<std::size_t>& finite_cols, DumpData& d) {
  // Keep the vectors of the columns asked for again (their storage is reused), drop others.
  std::erase_if(d.values, [&](const auto& kv) {
    return std::find(float_cols.begin(), float_cols.end(), kv.first) == float_cols.end();
  });
  std::erase_if(d.ints, [&](const auto& kv) {
    return std::find(int_cols.begin(), int_cols.end(), kv.first) == int_cols.end();
  });
  d.digits.clear();
  const std::size_t ncols = h.columns.size();
  // role[c]: 0 skip, 1 float, 2 int
  std::vector<std::uint8_t> role(ncols, 0), finite(ncols, 0);
  for (auto c : float_cols) {
    role[c] = 1;
    d.values[c].resize(h.rows);
    d.digits[c] = 0;
  }
  for (auto c : int_cols) {
    role[c] = 2;
    d.ints[c].resize(h.rows);
  }
  for (auto c : finite_cols) finite[c] = 1;
  std::vector<std::vector<double>*> fout(ncols, nullptr);
  std::vector<std::vector<std::int64_t>*> iout(ncols, nullptr);
  std::vector<int*> dig(ncols, nullptr);
  for (auto& [c, v] : d.values) fout[c] = &v;
  for (auto& [c, v] : d.ints) iout[c] = &v;
  for (auto& [c, v] : d.digits) dig[c] = &v;

  const char* p = text.data() + h.data_offset;
  const char* end = text.data() + text.size();
  std::int64_t line = h.data_line - 1;
  std::int64_t row = 0;
  while (row < h.rows) {
    if (p >= end)
      fail(at, line, at.offset + (p - text.data()),
           "expected " + std::to_string(h.rows) + " data lines, the frame ends after " +
               std::to_string(row));
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', end - p));
    const char* le = nl ? nl : end;
    ++line;
    const char* q = p;
    const std::uint64_t line_byte = at.offset + (p - text.data());
    p = nl ? nl + 1 : end;
    if (le > q && le[-1] == '\r') --le;
    if (blank_or_comment(q, le - q)) continue;
    std::size_t c = 0;
    while (true) {
      while (q < le && (*q == ' ' || *q == '\t')) ++q;
      if (q >= le) break;
      const char* tb = q;
      while (q < le && *q != ' ' && *q != '\t') ++q;
      if (c >= ncols) {
        c = ncols + 1;
        break;
      }
      if (role[c] == 1) {
        double v;
        const auto r = std::from_chars(tb, q, v);
        if (r.ec != std::errc() || r.ptr != q)
          fail(
              at, line, line_byte,
              "column '" + h.columns[c] + "': expected a number, got '" + std::string(tb, q) + "'");
        if (finite[c] && !std::isfinite(v))
          fail(at, line, line_byte,
               "column '" + h.columns[c] + "' is not finite ('" + std::string(tb, q) + "')");
        (*fout[c])[row] = v;
        if (row < 64) *dig[c] = std::max(*dig[c], significant_digits(tb, q));  // a sample is enough
      } else if (role[c] == 2) {
        std::int64_t v;
        auto r = std::from_chars(tb, q, v);
        if (r.ec != std::errc() || r.ptr != q) {
          // Some writers print integer columns as floats ("3.0"): accept exact integers.
          double dv;
          const auto rd = std::from_chars(tb, q, dv);
          if (rd.ec != std::errc() || rd.ptr != q || dv != std::floor(dv) ||
              std::abs(dv) > 9.007199254740992e15)
            fail(at, line, line_byte,
                 "column '" + h.columns[c] + "': expected an integer, got '" + std::string(tb, q) +
                     "'");
          v = static_cast<std::int64_t>(dv);
        }
        (*iout[c])[row] = v;
      }
      ++c;
    }
    if (c != ncols)
      fail(at, line, line_byte,
           "line has " +
               std::string(c > ncols ? "more than " + std::to_string(ncols) : std::to_string(c)) +
               " values, the header names " + std::to_string(ncols) + " columns");
    ++row;
  }
}

}  // namespace granpipe::io::lammps
