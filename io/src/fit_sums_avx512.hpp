// The mean-field fit's sums (granpipe/velocity_fit.hpp) eight rows at a time with AVX-512,
// on the CPUs that have it: a source fits every frame of a fixed box, and the one-pass
// scalar sums were 7% of reading a dump. Still of offsets from the first row; the order of
// the additions differs (eight partial sums, by row modulo 8, added at the end, with fused
// multiply-adds), so the sums differ from the scalar ones by rounding only.
#pragma once

#include <cstddef>

#include "granpipe/velocity_fit.hpp"
#include "lammps/decimal_avx512.hpp"

#if GRANPIPE_AVX512_DECIMALS
namespace granpipe::io {

/// detail::VelocityFitSums<D>::of(x, v, n), by AVX-512. Call only where
/// lammps::avx512::available().
void fit_sums_avx512(const double* x, const double* v, std::size_t n,
                     detail::VelocityFitSums<2>& out);
void fit_sums_avx512(const double* x, const double* v, std::size_t n,
                     detail::VelocityFitSums<3>& out);

}  // namespace granpipe::io
#endif
