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

/// This CPU (and its operating system) runs AVX-512 F, BW and DQ.
bool available();

/// Converts the tokens p + starts[k * step] for k < count into out[k * stride]. A token is
/// `[-]digits[.digits]`, 15 bytes at most, ended by ' ', '\t', '\r' or '\n' (an exponent,
/// a '+', inf, nan, a longer token: declined). The k of the declined tokens go to `declined`
/// (room for count), in order, and their out[k * stride] is left to the caller; returns
/// their number. Reads 16 bytes at each token. Call only where available().
std::size_t doubles(const char* p, const std::uint32_t* starts, std::size_t step, std::size_t count,
                    double* out, std::size_t stride, std::uint32_t* declined);

}  // namespace granpipe::io::lammps::avx512
#endif
