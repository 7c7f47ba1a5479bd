// The bulk of a dump's float columns converted four tokens per instruction, with AVX-512,
// on the CPUs that have it (checked at run time; the build stays baseline x86-64), and of
// its integer columns (ids, types) eight, where the tokens are of 7 bytes at most. Exact:
// each value is the double from_chars gives, by the same Clinger fast path as
// delimited_double (decimal.hpp), and what this path cannot prove exact it declines.
#pragma once

#include <cstddef>
#include <cstdint>

#include "decimal.hpp"

#if GRANPIPE_DELIMITED_DECIMALS
#define GRANPIPE_AVX512_DECIMALS 1
namespace granpipe::io::lammps::avx512 {

/// This CPU (and its operating system) runs AVX-512 F, BW, DQ and VL (and POPCNT, BMI1/2).
bool available();
/// available(), and VBMI2 too.
bool vbmi2();

/// Which of a chunk's token starts the k-th value to convert is: starts[(k / 12) * block +
/// offset[k % 12]] (12: three steps of four values). A column of lines of `step` tokens is
/// column(step); the `width` adjacent columns of a vector (x y z), row by row, are
/// rows(step, width), whose values are then the vector's storage in order.
struct TokenPattern {
  std::uint32_t offset[12];
  std::size_t block;

  static TokenPattern column(std::size_t step) { return rows(step, 1); }
  /// width divides 12.
  static TokenPattern rows(std::size_t step, std::size_t width) {
    TokenPattern t{};
    for (std::size_t i = 0; i < 12; ++i)
      t.offset[i] = static_cast<std::uint32_t>(i / width * step + i % width);
    t.block = 12 / width * step;
    return t;
  }
};

/// Converts the tokens p + start of value k (by `pattern`) for k < count into
/// out[k * stride]. A token is `[-]digits[.digits]` (no dot for the integers), 15 bytes at
/// most, ended by ' ', '\t', '\r' or '\n'; others (an exponent, a '+', inf, nan, a longer
/// token, an int32 out of range) are declined: their k go to `declined` (room for count), in
/// order, and their out[k * stride] is left to the caller. Returns the number declined. Reads
/// 16 bytes at each token. Call only where available().
std::size_t convert(const char* p, const std::uint32_t* starts, const TokenPattern& pattern,
                    std::size_t count, double* out, std::size_t stride, std::uint32_t* declined);
std::size_t convert(const char* p, const std::uint32_t* starts, const TokenPattern& pattern,
                    std::size_t count, std::int64_t* out, std::size_t stride,
                    std::uint32_t* declined);
std::size_t convert(const char* p, const std::uint32_t* starts, const TokenPattern& pattern,
                    std::size_t count, std::int32_t* out, std::size_t stride,
                    std::uint32_t* declined);

}  // namespace granpipe::io::lammps::avx512
#endif
