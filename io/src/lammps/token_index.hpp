// The first of the row parser's two passes over a chunk of dump lines: where every token
// starts and where every line ends, found 64 bytes at a time from byte masks (the
// structural index of simdjson's stage 1, for whitespace-separated numbers). The second pass
// (dump_frame.cpp) converts the tokens, each independently of the others.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "byte_masks.hpp"
#include "decimal_avx512.hpp"

#if GRANPIPE_DELIMITED_DECIMALS
namespace granpipe::io::lammps {

class TokenIndex {
 public:
  /// Indexes the whole lines among the n bytes at p (p starts a line): the tokens and line
  /// ends up to the last '\n'; what follows it is left for the next chunk. Reads n rounded up
  /// to 64 bytes, which must be readable. With AVX-512 where the CPU has it.
  void build(const char* p, std::size_t n);

  /// build() with SSE2 only.
  void build_baseline(const char* p, std::size_t n) {
    Scan scan = begin(n);
    for (std::size_t b = 0; b < n; b += 64) {
      std::uint64_t sep, nl, cr;
      masks(p + b, sep, nl, cr);
      const std::uint64_t first = scan.block(b, n, sep, nl, cr);
      flatten(starts_.data(), tokens_, static_cast<std::uint32_t>(b), first);
      for (; nl; nl &= nl - 1)
        newlines_[lines_++] = static_cast<std::uint32_t>(b) + std::countr_zero(nl);
    }
    end(scan);
  }

  std::size_t tokens() const { return tokens_; }
  std::size_t lines() const { return lines_; }  ///< whole lines: 0 if none ends in the n bytes
  /// Offsets from p: token k starts at start(k); line k ends at its '\n', newline(k). A
  /// token's end is not kept: one separator usually follows it, so the next start tells it.
  std::uint32_t start(std::size_t k) const { return starts_[k]; }
  const std::uint32_t* starts() const { return starts_.data(); }
  std::uint32_t newline(std::size_t k) const { return newlines_[k]; }
  /// A '\r' not followed by '\n' somewhere in the chunk.
  bool stray_cr() const { return stray_cr_; }

 private:
  friend struct TokenIndexAvx512;

  /// The state carried from one 64-byte block to the next.
  struct Scan {
    TokenIndex& index;
    std::uint64_t before = 1;  // the byte before p ends a line
    bool cr_at_63 = false;

    /// Block b's masks of separators, line feeds and carriage returns, made final (bytes past
    /// n are separators and not line ends; stray carriage returns noted); returns the mask of
    /// the bytes that start a token.
    std::uint64_t block(std::size_t b, std::size_t n, std::uint64_t& sep, std::uint64_t& nl,
                        std::uint64_t& cr) {
      if (n - b < 64) {
        const std::uint64_t valid = (std::uint64_t{1} << (n - b)) - 1;
        sep |= ~valid;
        nl &= valid;
        cr &= valid;
      }
      // A carriage return is a separator only right before a line feed ("\r\n"); elsewhere
      // the chunk is left to the line-by-line parser, which reports it as it always has.
      index.stray_cr_ |=
          ((cr & ~(nl >> 1)) & ~(std::uint64_t{1} << 63)) != 0 || (cr_at_63 && !(nl & 1));
      cr_at_63 = (cr >> 63) & 1;
      const std::uint64_t prev = (sep << 1) | before;  // bit i: byte i - 1 separates
      before = sep >> 63;
      return ~sep & prev;
    }
  };

  Scan begin(std::size_t n) {
    // A token is one byte at least, then a separator; a line end can be every byte (empty
    // lines); and up to 16 of each are written past their count.
    if (starts_.size() < n / 2 + 80) starts_.resize(n / 2 + 80);
    if (newlines_.size() < n + 16) newlines_.resize(n + 16);
    tokens_ = lines_ = 0;
    stray_cr_ = false;
    return Scan{*this};
  }
  void end(const Scan&) {
    // The tokens of the unfinished last line are not the chunk's.
    const std::uint32_t last = lines_ ? newlines_[lines_ - 1] : 0;
    while (tokens_ && (!lines_ || starts_[tokens_ - 1] > last)) --tokens_;
  }

  static void masks(const char* p, std::uint64_t& sep, std::uint64_t& nl, std::uint64_t& cr) {
    sep = nl = cr = 0;
    for (int q = 0; q < 4; ++q) {
      const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * q));
      const __m128i n = _mm_cmpeq_epi8(b, _mm_set1_epi8('\n'));
      const __m128i r = _mm_cmpeq_epi8(b, _mm_set1_epi8('\r'));
      const __m128i s = _mm_or_si128(_mm_or_si128(_mm_cmpeq_epi8(b, _mm_set1_epi8(' ')),
                                                  _mm_cmpeq_epi8(b, _mm_set1_epi8('\t'))),
                                     _mm_or_si128(n, r));
      const int shift = 16 * q;
      sep |= static_cast<std::uint64_t>(static_cast<unsigned>(_mm_movemask_epi8(s))) << shift;
      nl |= static_cast<std::uint64_t>(static_cast<unsigned>(_mm_movemask_epi8(n))) << shift;
      cr |= static_cast<std::uint64_t>(static_cast<unsigned>(_mm_movemask_epi8(r))) << shift;
    }
  }

  /// Appends base + the position of each set bit of m. Eight are written unconditionally
  /// (the values past the count are harmless), so a typical block of about
  /// seven tokens costs no data-dependent branch.
  static void flatten(std::uint32_t* out, std::size_t& n, std::uint32_t base, std::uint64_t m) {
    // The top bit makes every count defined: std::countr_zero tests for 0 with a branch on
    // baseline x86-64 (no TZCNT), and that branch mispredicts where m runs out.
    constexpr std::uint64_t kTop = std::uint64_t{1} << 63;
    const int count = bit_count(m);
    std::uint32_t* o = out + n;
    for (int k = 0; k < 8; ++k) {
      o[k] = base + static_cast<std::uint32_t>(__builtin_ctzll(m | kTop));
      m &= m - 1;
    }
    for (int k = 8; k < count; ++k) {
      o[k] = base + static_cast<std::uint32_t>(__builtin_ctzll(m | kTop));
      m &= m - 1;
    }
    n += static_cast<std::size_t>(count);
  }

  std::vector<std::uint32_t> starts_, newlines_;
  std::size_t tokens_ = 0, lines_ = 0;
  bool stray_cr_ = false;
};

#if GRANPIPE_AVX512_DECIMALS
/// TokenIndex::build with AVX-512: 64-byte masks in one compare each, the token starts
/// written sixteen at a time (token_index_avx512.cpp). Call only where avx512::available().
void build_avx512(TokenIndex& index, const char* p, std::size_t n);
/// The same with VBMI2: the offsets packed as bytes. Call only where avx512::vbmi2().
void build_avx512_vbmi2(TokenIndex& index, const char* p, std::size_t n);
#endif

inline void TokenIndex::build(const char* p, std::size_t n) {
#if GRANPIPE_AVX512_DECIMALS
  if (avx512::vbmi2()) return build_avx512_vbmi2(*this, p, n);
  if (avx512::available()) return build_avx512(*this, p, n);
#endif
  build_baseline(p, n);
}

}  // namespace granpipe::io::lammps
#endif  // GRANPIPE_DELIMITED_DECIMALS
