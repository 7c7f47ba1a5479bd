#include "dump_frame.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <set>

#include "decimal.hpp"
#include "decimal_avx512.hpp"
#include "granpipe/error.hpp"
#include "token_index.hpp"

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
      const std::int64_t box_line = line_no() + 1;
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
      // LAMMPS never writes an empty or inverted box; one means the header is damaged (and
      // a negative length would turn every volume and fractional coordinate inside out).
      if (!abc)
        for (int a = 0; a < 3; ++a)
          if (!(box.h(a, a) > 0)) {
            const char* ax = "xyz";
            fail(at, box_line + a, byte_of(b),
                 std::string("box: ") + ax[a] + "hi must exceed " + ax[a] + "lo (got " + ax[a] +
                     "lo " + std::to_string(box.origin[a]) + ", length " +
                     std::to_string(box.h(a, a)) + ")");
          }
      have_box = true;
    } else if (line.rfind("ITEM: ATOMS", 0) == 0 || line.rfind("ITEM: ENTRIES", 0) == 0) {
      const std::size_t skip = line.rfind("ITEM: ATOMS", 0) == 0 ? 11 : 13;
      h.local = skip == 13;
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

namespace {

/// parse_rows' state: the rows of one frame, converted line by line (the reference path,
/// which every line can take and which words every error) or, for the bulk of the rows,
/// a chunk at a time through the token index.
class RowReader {
 public:
  /// The whole frame in memory.
  RowReader(std::string_view text, const DumpHeader& h, const FrameOrigin& at,
            std::span<const ColumnSink> sinks)
      : h_(h),
        at_(at),
        sinks_(sinks),
        ncols_(h.columns.size()),
        begin_(text.data()),
        end_(text.data() + text.size()),
        base_(at.offset),
        line_(h.data_line - 1) {}

  /// The frame read on as the rows are converted, through a window that moves along it.
  RowReader(FrameStream& stream, const DumpHeader& h, const FrameOrigin& at,
            std::span<const ColumnSink> sinks)
      : RowReader(std::string_view(stream.buffer->data(), stream.filled), h, at, sinks) {
    stream_ = &stream;
    complete_ = stream.complete;
  }

  void run() {
    const char* p = begin_ + h_.data_offset;
    // The first rows go line by line: they also sample the digits written (a sample is
    // enough to tell %g output), which the chunked path does not.
    while (row_ < h_.rows && row_ < 64) p = line(whole_line(p));
#if GRANPIPE_DELIMITED_DECIMALS
    // Chunks of whole lines ending at least 64 bytes before the window's end, so that the
    // index's and the conversions' wide reads stay inside it.
    constexpr std::size_t kChunk = 1 << 16;
    while (row_ < h_.rows) {
      p = at_least(p, kChunk + 64 + 1);
      if (end_ - p <= 64 + 1) break;
      index_.build(p, std::min<std::size_t>(kChunk, static_cast<std::size_t>(end_ - 64 - p)));
      p = index_.lines() ? chunk(p) : line(whole_line(p));  // a line longer than a chunk
    }
#endif
    while (row_ < h_.rows) p = line(whole_line(p));
  }

 private:
  // The window: what is in memory of a streamed frame. Reading on keeps the bytes from the
  // current line on, moved to the front of the buffer; every pointer into the window is
  // taken again after it (line() and chunk() never read on).

  /// p, or where its bytes are after reading on, with at least n bytes from it in the
  /// window unless the frame ends sooner.
  const char* at_least(const char* p, std::size_t n) {
    if (complete_ || static_cast<std::size_t>(end_ - p) >= n) return p;
    read_on(p);
    return begin_;
  }
  /// The same, with the whole line at p in the window (its '\n', or the frame's end).
  const char* whole_line(const char* p) {
    while (!complete_ && !std::memchr(p, '\n', static_cast<std::size_t>(end_ - p))) {
      read_on(p);
      p = begin_;
    }
    return p;
  }
  void read_on(const char* keep) {
    ByteBuffer& buf = *stream_->buffer;
    const std::size_t kept = static_cast<std::size_t>(end_ - keep);
    base_ += static_cast<std::uint64_t>(keep - begin_);
    std::memmove(buf.data(), keep, kept);
    // A window's worth after what is kept (which is one line at most, or under a chunk).
    const std::size_t want = kept + stream_->window;
    if (buf.size() < want) buf.resize(want);
    std::size_t got = kept;
    while (got < want) {
      const std::size_t more = stream_->more(buf.data() + got, want - got);
      if (more == 0) {
        complete_ = true;
        break;
      }
      got += more;
    }
    begin_ = buf.data();
    end_ = begin_ + got;
  }

  std::uint64_t byte_of(const char* q) const {
    return base_ + static_cast<std::uint64_t>(q - begin_);
  }
  std::uint64_t here() const {
    return byte_of(line_start_);
  }

  /// The token starting at tb, for messages.
  std::string token(const char* tb) const {
    const char* te = tb;
    while (!ends_token(te, end_)) ++te;
    return std::string(tb, te);
  }

  [[noreturn]] void count_error(std::size_t got) const {
    fail(at_, line_, here(),
         "line has " +
             std::string(got > ncols_ ? "more than " + std::to_string(ncols_)
                                      : std::to_string(got)) +
             " values, the header names " + std::to_string(ncols_) + " columns");
  }

  /// Converts the value of column c at tb into its sink for the current row; returns the end
  /// of the token. Every check and message of a value is here.
  const char* value(const char* tb, std::size_t c) {
    const ColumnSink& s = sinks_[c];
    const std::size_t row = static_cast<std::size_t>(row_);
    if (s.kind == ColumnSink::Kind::kSkip) {
      while (!ends_token(tb, end_)) ++tb;
      return tb;
    }
    if (s.kind == ColumnSink::Kind::kF64) {
      double v;
      std::from_chars_result r{fast_double(tb, end_, v), std::errc()};
      if (!r.ptr) r = std::from_chars(tb, end_, v);
      if (r.ec != std::errc() || !ends_token(r.ptr, end_))
        fail(at_, line_, here(),
             "column '" + h_.columns[c] + "': expected a number, got '" + token(tb) + "'");
      if (s.finite && !std::isfinite(v))
        fail(at_, line_, here(),
             "column '" + h_.columns[c] + "' is not finite ('" + token(tb) + "')");
      static_cast<double*>(s.base)[row * s.stride] = v;
      if (s.digits && row_ < 64) *s.digits = std::max(*s.digits, significant_digits(tb, r.ptr));
      return r.ptr;
    }
    std::int64_t v;
    std::from_chars_result r{fast_int(tb, end_, v), std::errc()};
    if (!r.ptr) r = std::from_chars(tb, end_, v);
    if (r.ec != std::errc() || !ends_token(r.ptr, end_)) {
      // Some writers print integer columns as floats ("3.0"): accept exact integers.
      double dv;
      const auto rd = std::from_chars(tb, end_, dv);
      if (rd.ec != std::errc() || !ends_token(rd.ptr, end_) || dv != std::floor(dv) ||
          std::abs(dv) > 9.007199254740992e15)
        fail(at_, line_, here(),
             "column '" + h_.columns[c] + "': expected an integer, got '" + token(tb) + "'");
      v = static_cast<std::int64_t>(dv);
      r.ptr = rd.ptr;
    }
    put_int(c, v, tb);
    return r.ptr;
  }

  void put_int(std::size_t c, std::int64_t v, const char* tb) {
    const ColumnSink& s = sinks_[c];
    const std::size_t at = static_cast<std::size_t>(row_) * s.stride;
    if (s.kind == ColumnSink::Kind::kI64) {
      static_cast<std::int64_t*>(s.base)[at] = v;
    } else {
      if (v < INT32_MIN || v > INT32_MAX)
        fail(at_, line_, here(),
             "column '" + h_.columns[c] + "': " + token(tb) + " does not fit 32 bits");
      static_cast<std::int32_t*>(s.base)[at] = static_cast<std::int32_t>(v);
    }
  }

  /// One line at p, of any kind: data (a row), blank or comment (skipped). Returns the start
  /// of the next line.
  const char* line(const char* p) {
    if (p >= end_)
      fail(at_, line_ + 1, byte_of(p),
           "expected " + std::to_string(h_.rows) + " data lines, the frame ends after " +
               std::to_string(row_));
    ++line_;
    line_start_ = p;
    while (p < end_ && is_space(*p)) ++p;
    if (p == end_ || *p == '\n' || *p == '\r' || *p == '#') {  // blank or comment line
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', end_ - p));
      return nl ? nl + 1 : end_;
    }
    // One pass over the bytes: each number is converted where it starts and the conversion
    // finds its end, so a line is not scanned once for its end and again for its tokens.
    for (std::size_t c = 0; c < ncols_; ++c) {
      while (p < end_ && is_space(*p)) ++p;
      if (ends_token(p, end_)) count_error(c);  // end of the line
      p = value(p, c);
    }
    while (p < end_ && (is_space(*p) || *p == '\r')) ++p;
    if (p < end_ && *p != '\n') count_error(ncols_ + 1);
    if (p < end_) ++p;
    ++row_;
    return p;
  }

#if GRANPIPE_DELIMITED_DECIMALS
  /// The lines at p that index_ holds (64 bytes readable past them). A chunk whose every line holds
  /// exactly the header's count of tokens, none a comment, and which the rows do not run out
  /// in (nearly every chunk) is converted a column at a time by the delimited conversions,
  /// with no branch on the column's kind per value; a value they decline goes through
  /// value(). Any other chunk, or one where value() refuses something, is read line by line
  /// with line(), which reports the first bad line exactly as for any line. Returns where
  /// the next line starts.
  const char* chunk(const char* p) {
    const std::size_t lines = index_.lines();
    const char* const e = p + index_.newline(lines - 1) + 1;
    if (!regular(p, lines)) {
      while (p < e && row_ < h_.rows) p = line(p);
      return p;
    }
    const std::int64_t row0 = row_, line0 = line_;
    try {
      for (std::size_t c = 0; c < ncols_;) {
        const std::size_t width = run_width(c);
        columns(p, c, width, lines, row0, line0);
        c += width;
      }
    } catch (const FileIOError&) {
      row_ = row0;  // the first error in file order is the one to report
      line_ = line0;
      while (p < e && row_ < h_.rows) p = line(p);
      throw InternalError("parse_rows: a value refused by columns was accepted by lines");
    }
    row_ = row0 + static_cast<std::int64_t>(lines);
    line_ = line0 + static_cast<std::int64_t>(lines);
    return e;
  }

  /// Every line of the indexed chunk has ncols tokens and starts no comment; the rows do not
  /// end inside the chunk; no stray carriage return.
  bool regular(const char* p, std::size_t lines) const {
    if (index_.stray_cr() || index_.tokens() != lines * ncols_ ||
        row_ + static_cast<std::int64_t>(lines) > h_.rows)
      return false;
    for (std::size_t k = 0; k < lines; ++k) {
      const std::size_t first = k * ncols_, last = first + ncols_ - 1;
      if (index_.start(last) > index_.newline(k) || p[index_.start(first)] == '#' ||
          (k + 1 < lines && index_.start(last + 1) < index_.newline(k)))
        return false;
    }
    return true;
  }

  /// The bytes of token t, column c of line k of a regular chunk, if one separator follows
  /// it: up to the next token, or for the last column up to the line end ("\r\n" or "\n").
  /// Longer where more separators follow (aligned columns); the conversions then decline,
  /// and trimmed() has them try again.
  std::size_t span(const char* p, std::size_t t, std::size_t c, std::size_t k) const {
    if (c + 1 < ncols_) return index_.start(t + 1) - 1 - index_.start(t);
    const std::uint32_t lf = index_.newline(k);
    return lf - (p[lf - 1] == '\r') - index_.start(t);
  }
  static std::size_t trimmed(const char* tb, std::size_t len) {
    while (len && (tb[len - 1] == ' ' || tb[len - 1] == '\t' || tb[len - 1] == '\r')) --len;
    return len;
  }

  /// How many columns from c are converted together: with AVX-512, the adjacent columns of
  /// one float vector that is stored together (x y z of a position), so that their values
  /// are converted row by row into its storage in order (stored four at a time, where
  /// column by column each value is a store of its own); else 1.
  std::size_t run_width(std::size_t c) const {
#if GRANPIPE_AVX512_DECIMALS
    const ColumnSink& s = sinks_[c];
    const std::size_t width = s.stride;
    if (!avx512::available() || s.kind != ColumnSink::Kind::kF64 || width < 2 || 12 % width ||
        c + width > ncols_)
      return 1;
    for (std::size_t q = 1; q < width; ++q) {
      const ColumnSink& t = sinks_[c + q];
      if (t.kind != s.kind || t.stride != width ||
          t.base != static_cast<double*>(s.base) + q)  // the next component, in the same row
        return 1;
    }
    return width;
#else
    (void)c;
    return 1;
#endif
  }

  /// Columns [c, c + width) of every line of a regular chunk; width > 1 only where
  /// run_width() says.
  void columns(const char* p, std::size_t c, std::size_t width, std::size_t lines,
               std::int64_t row0, std::int64_t line0) {
    const ColumnSink& s = sinks_[c];
    // The slow path for value k of column cq: value() reads row_, line_ and line_start_.
    auto decline = [&](std::size_t cq, std::size_t k, const char* tb) {
      row_ = row0 + static_cast<std::int64_t>(k);
      line_ = line0 + static_cast<std::int64_t>(k) + 1;
      line_start_ = p + (k ? index_.newline(k - 1) + 1 : 0);
      value(tb, cq);
    };
    // Converts value k of column c + q with `convert`, which declines what is not its.
    auto one = [&](std::size_t q, std::size_t k, auto&& convert) {
      const std::size_t t = k * ncols_ + c + q;
      const char* tb = p + index_.start(t);
      const std::size_t len = span(p, t, c + q, k);
      if (convert(k * s.stride + q, tb, len)) return;
      const std::size_t shorter = trimmed(tb, len);
      if (shorter == len || !convert(k * s.stride + q, tb, shorter)) decline(c + q, k, tb);
    };
    // `out` is the place of column c's value of the chunk's first line; value k of column
    // c + q goes to out[k * stride + q].
    const std::size_t at = static_cast<std::size_t>(row0) * s.stride;
    // Four values at a time where the CPU can; what that declines, and everything
    // elsewhere, one at a time by `convert`.
    auto fast = [&](auto* out, auto&& convert) {
#if GRANPIPE_AVX512_DECIMALS
      if (avx512::available()) {
        const std::size_t count = lines * width;
        declined_.resize(count);
        const auto pattern = width > 1 ? avx512::TokenPattern::rows(ncols_, width)
                                       : avx512::TokenPattern::column(ncols_);
        const std::size_t n = avx512::convert(p, index_.starts() + c, pattern, count, out,
                                              width > 1 ? 1 : s.stride, declined_.data());
        for (std::size_t d = 0; d < n; ++d)
          one(declined_[d] % width, declined_[d] / width, convert);
        return;
      }
#endif
      (void)out;
      for (std::size_t k = 0; k < lines; ++k) one(0, k, convert);
    };
    // Each convert(i, tb, len) writes out[i].
    switch (s.kind) {
      case ColumnSink::Kind::kSkip:
        return;
      case ColumnSink::Kind::kF64: {
        double* out = static_cast<double*>(s.base) + at;
        fast(out, [&](std::size_t i, const char* tb, std::size_t len) {
          return delimited_double(tb, len, out[i]);
        });
        return;
      }
      case ColumnSink::Kind::kI64: {
        auto* out = static_cast<std::int64_t*>(s.base) + at;
        fast(out, [&](std::size_t i, const char* tb, std::size_t len) {
          return delimited_int(tb, len, out[i]);
        });
        return;
      }
      case ColumnSink::Kind::kI32: {
        auto* out = static_cast<std::int32_t*>(s.base) + at;
        fast(out, [&](std::size_t i, const char* tb, std::size_t len) {
          std::int64_t v;
          if (!delimited_int(tb, len, v) || v < INT32_MIN || v > INT32_MAX) return false;
          out[i] = static_cast<std::int32_t>(v);
          return true;  // out of range: value() reports it
        });
      }
    }
  }

  TokenIndex index_;
  std::vector<std::uint32_t> declined_;  // by the four-at-a-time conversion
#endif

  const DumpHeader& h_;
  const FrameOrigin& at_;
  std::span<const ColumnSink> sinks_;
  const std::size_t ncols_;
  const char* begin_;  // the window
  const char* end_;
  std::uint64_t base_;             // file offset of begin_
  FrameStream* stream_ = nullptr;  // null: the whole frame is in the window
  bool complete_ = true;           // end_ is the frame's end
  std::int64_t line_;              // line number of the line being read
  const char* line_start_ = nullptr;
  std::int64_t row_ = 0;
};

}  // namespace

namespace {
void check_sinks(const DumpHeader& h, std::span<const ColumnSink> sinks) {
  if (sinks.size() != h.columns.size())
    throw InternalError("parse_rows: " + std::to_string(sinks.size()) + " sinks for " +
                        std::to_string(h.columns.size()) + " columns");
}
}  // namespace

void parse_rows(std::string_view text, const DumpHeader& h, const FrameOrigin& at,
                std::span<const ColumnSink> sinks) {
  check_sinks(h, sinks);
  RowReader(text, h, at, sinks).run();
}

void parse_rows(FrameStream& stream, const DumpHeader& h, const FrameOrigin& at,
                std::span<const ColumnSink> sinks) {
  check_sinks(h, sinks);
  RowReader(stream, h, at, sinks).run();
}

namespace {
/// parse_data's storage and sinks; `parse` runs parse_rows on the sinks.
template <class Parse>
DumpData parse_data_with(const DumpHeader& h, const std::vector<std::size_t>& float_cols,
                         const std::vector<std::size_t>& int_cols,
                         const std::vector<std::size_t>& finite_cols, Parse&& parse) {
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
  parse(std::span<const ColumnSink>(sinks));
  return d;
}
}  // namespace

DumpData parse_data(std::string_view text, const DumpHeader& h, const FrameOrigin& at,
                    const std::vector<std::size_t>& float_cols,
                    const std::vector<std::size_t>& int_cols,
                    const std::vector<std::size_t>& finite_cols) {
  return parse_data_with(h, float_cols, int_cols, finite_cols,
                         [&](std::span<const ColumnSink> s) { parse_rows(text, h, at, s); });
}

DumpData parse_data(FrameStream& stream, const DumpHeader& h, const FrameOrigin& at,
                    const std::vector<std::size_t>& float_cols,
                    const std::vector<std::size_t>& int_cols,
                    const std::vector<std::size_t>& finite_cols) {
  return parse_data_with(h, float_cols, int_cols, finite_cols,
                         [&](std::span<const ColumnSink> s) { parse_rows(stream, h, at, s); });
}

}  // namespace granpipe::io::lammps
