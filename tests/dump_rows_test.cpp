// The dump row parser's chunked path (token index + delimited conversions) against answers
// found without it: every token split off by hand and converted by std::from_chars, on
// frames big enough that nearly all rows go through the chunks, in every formatting LAMMPS
// and hand-edited files produce; and errors deep inside a frame, which must name the same
// line, byte and value as the line-by-line path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "granpipe/error.hpp"
#include "lammps/decimal.hpp"
#include "lammps/decimal_avx512.hpp"
#include "lammps/dump_frame.hpp"
#include "lammps/dump_index.hpp"
#include "lammps/line_masks.hpp"
#include "lammps/token_index.hpp"

using namespace granpipe::io::lammps;

namespace {

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}

/// Random decimal text of every form the writers use.
std::string random_number(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> mant(-1, 1);
  std::uniform_int_distribution<int> ex(-30, 30), prec(1, 17), form(0, 9);
  const double x = mant(rng) * std::pow(10.0, ex(rng));
  char buf[64];
  switch (form(rng)) {
    case 0:
      std::snprintf(buf, sizeof buf, "%.*e", prec(rng), x);
      break;
    case 1:
      std::snprintf(buf, sizeof buf, "%.*f", prec(rng) % 12, x);
      break;
    case 2:
      std::snprintf(buf, sizeof buf, "%.0f", std::round(x * 1e6));  // an integer
      break;
    case 3:
      std::snprintf(buf, sizeof buf, "%.*E", prec(rng), x);
      break;
    default:
      std::snprintf(buf, sizeof buf, "%.*g", prec(rng), x);
  }
  return buf;
}

#if GRANPIPE_DELIMITED_DECIMALS
/// t in a buffer with `after` behind it and 32 readable bytes past its start.
struct Padded {
  char buf[96] = {};
  Padded(const std::string& t, const char* after) {
    std::memcpy(buf, t.data(), t.size());
    std::memcpy(buf + t.size(), after, std::strlen(after));
  }
};
#endif

}  // namespace

#if GRANPIPE_DELIMITED_DECIMALS
// A delimited conversion either declines or gives the very double from_chars gives for the
// whole token, whatever bytes follow the token.
TEST(Decimal, DelimitedNumbersAgreeWithFromCharsBitForBit) {
  std::mt19937_64 rng(11);
  std::size_t taken = 0, total = 0;
  for (int k = 0; k < 300000; ++k, ++total) {
    const std::string t = random_number(rng);
    for (const char* after : {" 7.5 12345678\n", "\n", "9999999999999999", "e+05 x"}) {
      const Padded p(t, after);
      double a = 0, b = 0;
      const bool ok = delimited_double(p.buf, t.size(), a);
      const auto r = std::from_chars(t.data(), t.data() + t.size(), b);
      ASSERT_EQ(r.ec, std::errc()) << t;
      ASSERT_EQ(r.ptr, t.data() + t.size()) << t;
      if (!ok) continue;
      taken += std::strcmp(after, "\n") == 0;
      ASSERT_EQ(bits(a), bits(b)) << "'" << t << "' followed by '" << after << "'";
    }
  }
  EXPECT_GT(taken, total / 2) << "most numbers take the delimited path";
  for (const char* s : {"0",
                        "-0",
                        "1.",
                        ".5",
                        "-.5",
                        "007.25",
                        "1e+05",
                        "1E-22",
                        "1e5",
                        "-1.5e-7",
                        "1234567.12345678",
                        "0.00000000000001",
                        "12345678",
                        "1e23",
                        "123456789.5",
                        "123456789012345",
                        "1e-20",
                        "1.5e-15",
                        "0.5e22",
                        "1e-22"}) {
    const Padded p(s, " 1\n");
    double a = 0, b = 0;
    ASSERT_TRUE(delimited_double(p.buf, std::strlen(s), a)) << s;
    std::from_chars(s, s + std::strlen(s), b);
    EXPECT_EQ(bits(a), bits(b)) << s;
  }
  // Declined: left to fast_double and from_chars, which accept or refuse them.
  for (const char* s : {"inf",
                        "nan",
                        "-",
                        ".",
                        "-.",
                        "1e",
                        "1e+",
                        "e5",
                        "1e400",
                        "1e1000",
                        "+1",
                        "1.2.3",
                        "1,5",
                        "0x1p3",
                        "1e-23",
                        "1e-24",
                        "1e37",
                        "1.5x",
                        "12345678901234567",
                        "1234567890123456",
                        "--1",
                        "1e-0005",
                        "3\r"}) {
    const Padded p(s, " 1\n");
    double a = 0;
    EXPECT_FALSE(delimited_double(p.buf, std::strlen(s), a)) << s;
  }
}

TEST(Decimal, DelimitedIntegersAgreeWithFromChars) {
  std::mt19937_64 rng(5);
  for (int k = 0; k < 100000; ++k) {
    const std::int64_t v = static_cast<std::int64_t>(rng() >> (rng() % 64)) * (k % 2 ? -1 : 1);
    const std::string t = std::to_string(v);
    const Padded p(t, " 42 7\n");
    std::int64_t a = 0;
    const bool ok = delimited_int(p.buf, t.size(), a);
    ASSERT_EQ(ok, t.size() - (v < 0) <= 16) << t;
    if (ok) {
      ASSERT_EQ(a, v) << t;
    }
  }
  for (const char* s : {"", "-", "1.0", "3e2", "+3", "1x", "12345678901234567"}) {
    const Padded p(s, " 1\n");
    std::int64_t a = 0;
    EXPECT_FALSE(delimited_int(p.buf, std::strlen(s), a)) << s;
  }
}
#endif

#if GRANPIPE_AVX512_DECIMALS
namespace {

/// What the four-at-a-time conversion must take, decided without it: [-]digits[.digits] or
/// [-][digits].digits (no dot for an integer), at least one digit, 15 bytes at most.
bool plain(const std::string& t, bool integer) {
  if (t.empty() || t.size() > 15) return false;
  std::size_t k = t[0] == '-', digits = 0, dots = 0;
  for (; k < t.size(); ++k) {
    if (t[k] >= '0' && t[k] <= '9')
      ++digits;
    else if (t[k] == '.')
      ++dots;
    else
      return false;
  }
  return digits > 0 && dots <= (integer ? 0u : 1u);
}

/// Tokens of every kind: written by printf, hand-made digit strings with and without a sign
/// and a dot, some with a stray byte, and the edge cases.
std::vector<std::string> four_at_a_time_tokens(std::mt19937_64& rng) {
  std::vector<std::string> tokens = {
      "0", "-0", "1", "5.", ".5", "-.5", "-5.", "123456789012345", "-12345678901234",
      "999999999999999", "9.99999999999999", "0.1", "-0.0", "007", "00000000000001.",
      "900719925474099", ".00000000000001", "-", ".", "-.", "1e5", "+1", "1.2.3", "--1", "1-",
      "nan", "inf", "1234567890123456", "1.23456789012345", "1.5e-3", "1,5", "0x10", "5\x01",
      "2147483647", "-2147483648", "2147483648", "-2147483649",
      // 7 bytes and 8: the longest integers eight at a time
      "9999999", "-999999", "0000000", "99999999", "-9999999", "1234567.", "-0000000"};
  std::uniform_int_distribution<int> len(1, 17), digit(0, 9), form(0, 20);
  for (int k = 0; k < 400000; ++k) {
    const int f = form(rng);
    std::string t;
    if (f < 4) {
      t = random_number(rng);
    } else {
      const int n = len(rng), dot = f < 14 ? static_cast<int>(rng() % (n + 1)) : -1;
      if (f < 10) t += '-';
      for (int j = 0; j < n; ++j) {
        if (j == dot) t += '.';
        t += static_cast<char>('0' + digit(rng));
      }
      if (f == 20) t[rng() % t.size()] = "e+-.x\x01"[rng() % 6];
    }
    tokens.push_back(t);
  }
  return tokens;
}

/// Converts the tokens as a column of T (between other, skipped columns, with random
/// separators, at strides 1 and 3) and checks each taken one against from_chars and each
/// declined one against plain(); `taken`: how many were taken.
template <class T>
void check_four_at_a_time(const std::vector<std::string>& tokens, std::mt19937_64& rng,
                          std::size_t& taken) {
  constexpr bool kInteger = !std::is_same_v<T, double>;
  const char* separators[] = {" ", "\n", "\t", "\r\n", "   "};
  // Value k's token is at starts[index(k)] by the pattern: a column of lines of two tokens
  // (the second skipped), or three columns of lines of four, row by row (a vector's x y z).
  for (const bool rows : {false, true}) {
    const auto pattern = rows ? avx512::TokenPattern::rows(4, 3) : avx512::TokenPattern::column(2);
    auto index = [&](std::size_t k) { return k / 12 * pattern.block + pattern.offset[k % 12]; };
    std::string text;
    std::vector<std::uint32_t> starts(index(tokens.size() + 11) + 1, 0);
    for (std::size_t k = 0; k < tokens.size(); ++k) {
      starts[index(k)] = static_cast<std::uint32_t>(text.size());
      text += tokens[k] + separators[rng() % 5];
    }
    text.append(64, ' ');
    taken = 0;
    for (const std::size_t stride : {1, 3}) {
      std::vector<T> out(tokens.size() * stride, T(-7));
      std::vector<std::uint32_t> declined(tokens.size());
      const std::size_t n = avx512::convert(text.data(), starts.data(), pattern, tokens.size(),
                                            out.data(), stride, declined.data());
      std::size_t d = 0;
      for (std::size_t k = 0; k < tokens.size(); ++k) {
        const std::string& t = tokens[k];
        const bool was_declined = d < n && declined[d] == k;
        d += was_declined;
        T want{};
        const auto r = std::from_chars(t.data(), t.data() + t.size(), want);
        const bool fits = r.ec == std::errc() && r.ptr == t.data() + t.size();
        const bool in_last_group = k >= tokens.size() / 4 * 4;  // fewer than four: declined
        ASSERT_EQ(was_declined, in_last_group || !plain(t, kInteger) || (kInteger && !fits))
            << "'" << t << "'";
        if (was_declined) continue;
        ASSERT_TRUE(fits) << t;
        if constexpr (kInteger)
          ASSERT_EQ(out[k * stride], want) << "'" << t << "' stride " << stride;
        else
          ASSERT_EQ(bits(out[k * stride]), bits(want)) << "'" << t << "' stride " << stride;
        taken += stride == 1;
      }
      EXPECT_EQ(d, n);
    }
  }
}

}  // namespace

// The AVX-512 token index finds what the SSE2 one finds: the same token starts, line ends
// and stray carriage returns, in text of every byte the dumps hold (and some they don't),
// whatever its length.
TEST(TokenIndex, Avx512BuildAgreesWithTheBaseline) {
  if (!avx512::available()) GTEST_SKIP() << "this CPU has no AVX-512 (or GRANPIPE_NO_AVX512)";
  std::mt19937_64 rng(31);
  // Every third text is of one-byte tokens and empty lines only: blocks with more than 16,
  // 32 and 48 line ends, and with 32 token starts ("0 0 0"), which the VBMI2 build widens
  // in several steps.
  const char alphabet[] = "0123456789.-e+  \t\n\n\r#x\x01";
  std::string zeros;  // "0 0 0 ... 0 \n", long enough for blocks of 32 token starts
  for (int k = 0; k < 40; ++k) zeros += "0 ";
  const std::string dense[] = {"0 \n", "\n\n\n\n\n\n\n0", zeros + "\n"};
  std::size_t strays = 0, most_starts = 0, most_lines = 0;
  for (int round = 0; round < 3000; ++round) {
    const std::size_t n = 1 + rng() % 700;
    std::string text(n + 64, ' ');
    const std::size_t kinds = round % 2 ? sizeof alphabet - 1 : 19;  // some without \r
    const std::string_view pattern = dense[rng() % 3];
    for (std::size_t k = 0; k < n; ++k)
      text[k] = round % 3 == 0 ? (pattern.size() > 10 ? pattern[k % pattern.size()]
                                                      : pattern[rng() % pattern.size()])
                               : alphabet[rng() % kinds];
    TokenIndex b;
    b.build_baseline(text.data(), n);
    auto same = [&](const TokenIndex& a, const char* which) {
      ASSERT_EQ(a.tokens(), b.tokens()) << which << " " << round;
      ASSERT_EQ(a.lines(), b.lines()) << which << " " << round;
      ASSERT_EQ(a.stray_cr(), b.stray_cr()) << which << " " << round;
      for (std::size_t k = 0; k < a.tokens(); ++k)
        ASSERT_EQ(a.start(k), b.start(k)) << which << " " << round;
      for (std::size_t k = 0; k < a.lines(); ++k)
        ASSERT_EQ(a.newline(k), b.newline(k)) << which << " " << round;
    };
    TokenIndex a;
    build_avx512(a, text.data(), n);
    same(a, "AVX-512");
    if (avx512::vbmi2()) {
      TokenIndex v;
      build_avx512_vbmi2(v, text.data(), n);
      same(v, "VBMI2");
    }
    strays += b.stray_cr();
    std::vector<std::size_t> starts(n / 64 + 1), lines(n / 64 + 1);
    for (std::size_t k = 0; k < b.tokens(); ++k) ++starts[b.start(k) / 64];
    for (std::size_t k = 0; k < b.lines(); ++k) ++lines[b.newline(k) / 64];
    most_starts = std::max(most_starts, *std::max_element(starts.begin(), starts.end()));
    most_lines = std::max(most_lines, *std::max_element(lines.begin(), lines.end()));
  }
  EXPECT_GT(strays, 100u);
  EXPECT_LT(strays, 2000u);
  EXPECT_EQ(most_starts, 32u);
  EXPECT_GT(most_lines, 48u);
}

// The frame index's line masks: the same bits and counts by AVX-512 as by SSE2, on texts of
// the bytes that matter to them (digits, '-', '\n') and of those that must not (the bytes
// either side of the digits, '+', '.', and bytes above 0x7f, which SSE2 compares as
// negative).
TEST(LineMasks, Avx512AgreesWithTheBaseline) {
  if (!avx512::available()) GTEST_SKIP() << "this CPU has no AVX-512 (or GRANPIPE_NO_AVX512)";
  std::mt19937_64 rng(37);
  const char alphabet[] = "0123456789-\n\n /:+.\x80\xb9\xff";
  std::size_t newlines = 0, starts = 0;
  for (int round = 0; round < 500; ++round) {
    const std::size_t blocks = 1 + rng() % LineMasks::kBlocks;
    std::string text(64 * blocks + 1, ' ');
    for (char& c : text) c = alphabet[rng() % (sizeof alphabet - 1)];
    LineMasks a;
    line_masks_avx512(text.data(), blocks, a);
    for (std::size_t i = 0; i < blocks; ++i) {
      std::uint64_t b_newlines, b_starts;
      block_masks(text.data() + 64 * i, b_newlines, b_starts);
      ASSERT_EQ(a.newlines[i], b_newlines) << round << " block " << i;
      ASSERT_EQ(a.starts[i], b_starts) << round << " block " << i;
      ASSERT_EQ(a.counts[i], bit_count(b_newlines)) << round << " block " << i;
      ASSERT_EQ(a.counts[i], std::popcount(a.newlines[i]));
      for (int j = 0; j < 64; ++j) {  // and both are what they say
        const char c = text[64 * i + static_cast<std::size_t>(j) + 1];
        ASSERT_EQ((a.newlines[i] >> j) & 1, text[64 * i + static_cast<std::size_t>(j)] == '\n');
        ASSERT_EQ((a.starts[i] >> j) & 1, (c >= '0' && c <= '9') || c == '-');
      }
      newlines += a.counts[i];
      starts += static_cast<std::size_t>(std::popcount(a.starts[i]));
    }
  }
  EXPECT_GT(newlines, 1000u);
  EXPECT_GT(starts, 1000u);
}

// Every token of the plain form is converted, to the value from_chars gives (bit for bit),
// and every other token is declined and left alone, whatever the separators and the stride.
TEST(Decimal, FourAtATimeTakesExactlyThePlainNumbersBitForBit) {
  if (!avx512::available()) GTEST_SKIP() << "this CPU has no AVX-512 (or GRANPIPE_NO_AVX512)";
  std::mt19937_64 rng(23);
  const std::vector<std::string> tokens = four_at_a_time_tokens(rng);
  std::size_t taken = 0;
  check_four_at_a_time<double>(tokens, rng, taken);
  EXPECT_GT(taken, tokens.size() / 2);
  check_four_at_a_time<std::int64_t>(tokens, rng, taken);
  EXPECT_GT(taken, tokens.size() / 8);
  check_four_at_a_time<std::int32_t>(tokens, rng, taken);
  EXPECT_GT(taken, tokens.size() / 20);
}
#endif

namespace {

constexpr int kCols = 7;  // id type x y z q(skipped) image

/// A frame of `rows` atoms in every formatting (random per row and per value), with blank,
/// comment and CRLF lines in places; `data` receives each data line's text.
std::string make_frame(int rows, std::uint64_t seed, std::vector<std::string>& data) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, 99);
  std::string s = "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n" + std::to_string(rows) +
                  "\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
                  "ITEM: ATOMS id type x y z q ix\n";
  for (int r = 0; r < rows; ++r) {
    // Odd lines in a few places only: a chunk holding one is read line by line, and the
    // chunks without, nearly all, a column at a time.
    const int extra = r % 5000 == 1000 || (r > 200 && r < 260) ? pick(rng) % 4 : 3;
    if (extra == 0) s += "\n";
    if (extra == 1) s += "# one two three four five six\n";  // as many tokens as columns
    if (extra == 2) s += "   \t \n";
    const auto sep = [&] {
      const int k = pick(rng);
      return k < 90 ? std::string(" ") : k < 95 ? std::string("\t") : std::string("   ");
    };
    std::string line = pick(rng) < 5 ? "  " : "";
    line += std::to_string(1 + 3 * r) + sep();
    line += (pick(rng) < 10 ? std::string("2.0") : std::to_string(1 + r % 4)) + sep();
    for (int c = 0; c < 4; ++c) line += random_number(rng) + sep();
    line += std::to_string(static_cast<int>(rng() % 2000001) - 1000000);
    if (pick(rng) < 5) line += "  ";
    data.push_back(line);
    s += line + ((r / 3000) % 2 ? "\r\n" : "\n");  // rows 3000-5999 end in CRLF
  }
  return s;
}

/// The reference: the line split at spaces and tabs, each value by std::from_chars.
struct Expected {
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> type, image;
  std::vector<double> xyz;
};

Expected expected(const std::vector<std::string>& lines) {
  Expected e;
  for (const std::string& l : lines) {
    std::vector<std::string> t;
    std::size_t k = 0;
    while (k < l.size()) {
      while (k < l.size() && (l[k] == ' ' || l[k] == '\t')) ++k;
      const std::size_t b = k;
      while (k < l.size() && l[k] != ' ' && l[k] != '\t') ++k;
      if (k > b) t.push_back(l.substr(b, k - b));
    }
    EXPECT_EQ(t.size(), static_cast<std::size_t>(kCols)) << l;
    std::int64_t id = 0;
    std::from_chars(t[0].data(), t[0].data() + t[0].size(), id);
    e.id.push_back(id);
    double type = 0;
    std::from_chars(t[1].data(), t[1].data() + t[1].size(), type);
    e.type.push_back(static_cast<std::int32_t>(type));
    for (int c = 2; c < 5; ++c) {
      double v = 0;
      std::from_chars(t[c].data(), t[c].data() + t[c].size(), v);
      e.xyz.push_back(v);
    }
    std::int32_t im = 0;
    std::from_chars(t[6].data(), t[6].data() + t[6].size(), im);
    e.image.push_back(im);
  }
  return e;
}

struct Parsed {
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> type, image;
  std::vector<double> xyz;
  int digits = 0;
};

/// How parse() hands the frame to parse_rows: all at once (window 0), or streamed, its first
/// bytes the header and `first` more, then windows of `window` bytes read in pieces of
/// random sizes (a file's short reads).
struct Feed {
  std::size_t first = 0, window = 0;
  std::uint64_t seed = 1;
};
Feed feed;  // the one the tests below use

Parsed parse(const std::string& text, std::int64_t rows) {
  const FrameOrigin at{"big.dump", 3, 1000, 101};
  const DumpHeader h = parse_header(text, at);
  Parsed p;
  p.id.resize(rows);
  p.type.resize(rows);
  p.image.resize(rows);
  p.xyz.resize(3 * rows);
  std::vector<ColumnSink> s(kCols);
  s[0] = {ColumnSink::Kind::kI64, p.id.data(), 1, false, nullptr};
  s[1] = {ColumnSink::Kind::kI32, p.type.data(), 1, false, nullptr};
  for (int c = 0; c < 3; ++c)
    s[2 + c] = {ColumnSink::Kind::kF64, p.xyz.data() + c, 3, true, &p.digits};
  s[6] = {ColumnSink::Kind::kI32, p.image.data(), 1, false, nullptr};
  if (!feed.window) {
    parse_rows(text, h, at, s);
    return p;
  }
  ByteBuffer buffer(text.begin(), text.begin() + std::min(text.size(), h.data_offset + feed.first));
  FrameStream stream;
  stream.buffer = &buffer;
  stream.filled = buffer.size();
  stream.complete = buffer.size() == text.size();
  stream.window = feed.window;
  std::mt19937_64 rng(feed.seed);
  stream.more = [&, at = buffer.size()](char* out, std::size_t n) mutable {
    n = std::min({n, text.size() - at, static_cast<std::size_t>(1 + rng() % 9000)});
    std::memcpy(out, text.data() + at, n);
    at += n;
    return n;
  };
  parse_rows(stream, h, at, s);
  return p;
}

/// Runs `body` with the frame given whole, then streamed in small windows (so that lines,
/// chunks and errors fall across the windows' ends) and in large ones.
template <class Body>
void whole_and_streamed(Body&& body) {
  for (const Feed f : {Feed{}, Feed{0, 5000, 3}, Feed{700, 70000, 4}, Feed{200000, 1 << 20, 5}}) {
    feed = f;
    SCOPED_TRACE("window " + std::to_string(f.window));
    body();
  }
  feed = Feed{};
}

std::string error_of(const std::string& text, std::int64_t rows) {
  try {
    parse(text, rows);
  } catch (const granpipe::FileIOError& e) {
    return e.what();
  }
  return "no error";
}

/// Byte of the start of the last line beginning with `line` in the text, and its line number
/// in a file whose frame starts at line 101.
std::pair<std::size_t, std::int64_t> where(const std::string& text, const std::string& line) {
  const std::size_t b = text.rfind("\n" + line) + 1;
  return {b, 101 + std::count(text.begin(), text.begin() + b, '\n')};
}

}  // namespace

TEST(DumpRows, BigFramesAgreeWithAPlainTokenizerInEveryFormatting) {
  whole_and_streamed([] {
    for (const int rows : {20000, 63, 64, 65, 700}) {
      std::vector<std::string> lines;
      const std::string text = make_frame(rows, 17 + rows, lines);
      const Expected e = expected(lines);
      const Parsed p = parse(text, rows);
      ASSERT_EQ(p.id, e.id) << rows;
      ASSERT_EQ(p.type, e.type) << rows;
      ASSERT_EQ(p.image, e.image) << rows;
      for (std::size_t k = 0; k < e.xyz.size(); ++k)
        ASSERT_EQ(bits(p.xyz[k]), bits(e.xyz[k])) << "row " << k / 3 << ": " << lines[k / 3];
      EXPECT_GE(p.digits, 15) << "the sampled rows include %.17g numbers";
    }
  });
}

// A run of empty lines among the rows has a line end in every byte: more line ends than a
// chunk can hold tokens. They are skipped, and the rows after them still read.
TEST(DumpRows, LongRunsOfEmptyLinesAmongTheRows) {
  std::string text =
      "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n300\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 "
      "1\nITEM: ATOMS id type x y z q ix\n";
  for (int r = 0; r < 300; ++r) {
    if (r == 150) text += std::string(200000, '\n');
    text += std::to_string(1 + 3 * r) + " 1 0.5 -0.25 " + std::to_string(r) + " 0 " +
            std::to_string(r % 3 - 1) + "\n";
  }
  const Parsed p = parse(text, 300);
  for (int r = 0; r < 300; ++r) {
    ASSERT_EQ(p.id[r], 1 + 3 * r);
    ASSERT_EQ(p.xyz[3 * r + 2], r);
    ASSERT_EQ(p.image[r], r % 3 - 1);
  }
}

TEST(DumpRows, AnErrorDeepInAFrameNamesItsLineByteAndValue) {
  whole_and_streamed([] {
    std::vector<std::string> lines;
    const std::string good = make_frame(12000, 99, lines);
    const auto replace = [&](std::string text, std::size_t row, const std::string& with) {
      const std::size_t b = text.find("\n" + lines[row]) + 1;
      return text.replace(b, lines[row].size(), with);
    };
    // `line` is the text of the bad line, which must be the one named.
    const auto expect_at = [&](const std::string& text, const std::string& line,
                               const std::string& what) {
      const std::string e = error_of(text, 12000);
      const auto [byte, number] = where(text, line);
      EXPECT_NE(e.find("big.dump:" + std::to_string(number) + " (frame 3)"), std::string::npos)
          << e << "\nexpected line " << number;
      EXPECT_NE(e.find("(byte " + std::to_string(1000 + byte) + ")"), std::string::npos) << e;
      EXPECT_NE(e.find(what), std::string::npos) << e;
    };
    const std::string l5000 = "15001 1 0.5 1.2.3 0.5 1 0";
    expect_at(replace(good, 5000, l5000), l5000, "column 'y': expected a number, got '1.2.3'");
    // Two bad values: a late column of one row and an early column of the next. The first in
    // the file is reported, though a chunk is converted a column at a time.
    const std::string l4000 = "12001 1 0.5 0.5 0.5 1 x", l4001 = "12004 y 0.5 0.5 0.5 1 0";
    expect_at(replace(replace(good, 4000, l4000), 4001, l4001), l4000,
              "column 'ix': expected an integer, got 'x'");
    const std::string l7000 = "21001 1 0.5 0.5 0.5 1", l7001 = "21004 1 0.5 0.5 0.5 1 2 3";
    expect_at(replace(good, 7000, l7000), l7000, "line has 6 values, the header names 7 columns");
    expect_at(replace(good, 7001, l7001), l7001, "line has more than 7 values");
    const std::string l9000 = "27001 1 0.5 0.5 0.5 1 3000000000";
    expect_at(replace(good, 9000, l9000), l9000, "column 'ix': 3000000000 does not fit 32 bits");
    const std::string l9500 = "28501 1 0.5 -inf 0.5 1 0";
    expect_at(replace(good, 9500, l9500), l9500, "column 'y' is not finite ('-inf')");
    // A carriage return inside a line ends a value, and the line then lacks the rest.
    const std::string l11000 = "33001 1 0.5 0.5\r0.5 1 0";
    expect_at(replace(good, 11000, l11000), l11000, "line has 4 values");
    // Cut inside row 11,500: the message names that line.
    const std::size_t cut = good.find("\n" + lines[11500]) + 4;
    expect_at(good.substr(0, cut), lines[11500].substr(0, 3), "line has 1 values");
  });
}

// A line longer than the window (a comment of 300 kB) grows it; the rows after it read.
TEST(DumpRows, ALineLongerThanTheWindow) {
  std::vector<std::string> lines;
  std::string text = make_frame(3000, 7, lines);
  const std::size_t at = text.find("\n" + lines[2000]) + 1;
  text.insert(at, "# " + std::string(300000, 'x') + "\n");
  const Parsed whole = parse(text, 3000);
  feed = Feed{10, 4096, 9};
  const Parsed streamed = parse(text, 3000);
  feed = Feed{};
  EXPECT_EQ(streamed.id, whole.id);
  EXPECT_EQ(streamed.xyz, whole.xyz);
  EXPECT_EQ(streamed.image, whole.image);
  EXPECT_EQ(whole.id.back(), 1 + 3 * 2999);
}

namespace {

/// Three frames of `rows` atoms; frame 0 has blank, comment and leading-space lines among its
/// data, frame 1 ends its lines with CRLF, frame 2 is plain. `starts` receives the offset of
/// each frame's first line and of each of frame 2's data lines.
std::string make_dump(int rows, std::vector<std::size_t>& frame_starts,
                      std::vector<std::size_t>& frame2_lines) {
  std::string s;
  for (int f = 0; f < 3; ++f) {
    const std::string nl = f == 1 ? "\r\n" : "\n";
    frame_starts.push_back(s.size());
    s += "ITEM: TIMESTEP" + nl + std::to_string(100 * f) + nl + "ITEM: NUMBER OF ATOMS" + nl +
         std::to_string(rows) + nl + "ITEM: BOX BOUNDS pp pp pp" + nl + "0 1" + nl + "0 1" + nl +
         "0 1" + nl + "ITEM: ATOMS id x" + nl;
    for (int r = 0; r < rows; ++r) {
      if (f == 0 && r % 700 == 5) s += "\n# a comment\n   \n";
      if (f == 2) frame2_lines.push_back(s.size());
      s += (f == 0 && r % 900 == 7 ? "  " : "") + std::to_string(r + 1) + " " +
           std::to_string(-0.001 * r) + nl;
    }
  }
  return s;
}

std::string write_file(const std::string& name, const std::string& text) {
  // Per process: this test runs twice at once (with and without AVX-512) under ctest -j.
  const std::string p = ::testing::TempDir() + std::to_string(::getpid()) + "_" + name;
  std::FILE* f = std::fopen(p.c_str(), "wb");
  std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
  return p;
}

std::int64_t line_at(const std::string& text, std::size_t offset) {
  return 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(offset), '\n');
}

}  // namespace

// The index scan skips data lines 64 bytes at a time; it must find the frames, lines and
// damage the line-by-line rules define, wherever the bytes fall.
TEST(DumpIndex, BulkSkippedDataLinesCountAsLineByLine) {
  std::vector<std::size_t> starts, lines2;
  const std::string text = make_dump(3000, starts, lines2);
  const DumpIndex whole = index_dump(write_file("bulk.dump", text), false);
  ASSERT_FALSE(whole.damage) << whole.damage->what;
  ASSERT_EQ(whole.frames.size(), 3u);
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(whole.frames[f].offset, starts[f]);
    EXPECT_EQ(whole.frames[f].line, line_at(text, starts[f]));
    EXPECT_EQ(whole.frames[f].length, (f < 2 ? starts[f + 1] : text.size()) - starts[f]);
    EXPECT_EQ(whole.frames[f].rows, 3000);
  }
  // Frame 1 is 500 lines short: the next frame's first line is where the damage is.
  std::string shortened = text;
  const std::size_t cut_from = text.find("\n2501 ", starts[1]) + 1;
  shortened.erase(cut_from, starts[2] - cut_from);
  const DumpIndex s = index_dump(write_file("short.dump", shortened), false);
  ASSERT_EQ(s.frames.size(), 1u);
  ASSERT_TRUE(s.damage);
  EXPECT_EQ(s.damage->offset, cut_from);
  EXPECT_EQ(s.damage->line, line_at(shortened, cut_from));
  EXPECT_NE(s.damage->what.find("frame 1 (step 100): 2500 of 3000 atom lines, then 'ITEM: "
                                "TIMESTEP'"),
            std::string::npos)
      << s.damage->what;
  // Cut anywhere in frame 2 (before its last line): two frames, and the damage counts every
  // line begun before the cut.
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<std::size_t> at(lines2.front() + 1, lines2.back() - 1);
  for (int trial = 0; trial < 40; ++trial) {
    const std::size_t cut = trial == 0 ? lines2[1234] : at(rng);  // one exactly at a line start
    const DumpIndex c = index_dump(write_file("cut.dump", text.substr(0, cut)), false);
    ASSERT_EQ(c.frames.size(), 2u) << cut;
    ASSERT_TRUE(c.damage) << cut;
    const auto begun = std::lower_bound(lines2.begin(), lines2.end(), cut) - lines2.begin();
    EXPECT_NE(c.damage->what.find("frame 2 (step 200): " + std::to_string(begun) +
                                  " of 3000 atom lines, then end of file"),
              std::string::npos)
        << "cut at " << cut << ": " << c.damage->what;
  }
}
