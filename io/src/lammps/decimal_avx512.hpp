// The bulk of a dump's float columns converted four tokens per instruction, with AVX-512,
// on the CPUs that have it (checked at run time; the build stays baseline x86-64). Exact:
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

/// Converts the tokens p + starts[k * step] for k < count into out[k * stride]. A token is
/// `[-]digits[.digits]` (no dot for the integers), 15 bytes at most, ended by ' ', '\t',
/// '\r' or '\n'; others (an exponent, a '+', inf, nan, a longer token, an int32 out of
/// range) are declined: their k go to `declined` (room for count), in order, and their
/// out[k * stride] is left to the caller. Returns the number declined. Reads 16 bytes at
/// each token. Call only where available().
std::size_t convert(const char* p, const std::uint32_t* starts, std::size_t step, std::size_t count,
                    double* out, std::size_t stride, std::uint32_t* declined);
std::size_t convert(const char* p, const std::uint32_t* starts, std::size_t step, std::size_t count,
                    std::int64_t* out, std::size_t stride, std::uint32_t* declined);
std::size_t convert(const char* p, const std::uint32_t* starts, std::size_t step, std::size_t count,
                    std::int32_t* out, std::size_t stride, std::uint32_t* declined);

}  // namespace granpipe::io::lammps::avx512
#endif
