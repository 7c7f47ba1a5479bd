#include "fit_sums_avx512.hpp"

#if GRANPIPE_AVX512_DECIMALS
#include <cstring>

#include "lammps/avx512_target.hpp"

namespace granpipe::io {

namespace {

/// Eight rows of D values at p, as D vectors of one component each.
template <int D>
GRANPIPE_AVX512 inline void components(const double* p, __m512d* out) {
  const __m512d a = _mm512_loadu_pd(p), b = _mm512_loadu_pd(p + 8);
  if constexpr (D == 2) {
    out[0] = _mm512_permutex2var_pd(a, _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14), b);
    out[1] = _mm512_permutex2var_pd(a, _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15), b);
  } else {
    // Component k of row i is p[3 i + k]: rows 0-4 (and 5 for k = 0) from a and b, the rest
    // from c = p[16..23].
    const __m512d c = _mm512_loadu_pd(p + 16);
    const __m512d t0 = _mm512_permutex2var_pd(a, _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0), b);
    const __m512d t1 = _mm512_permutex2var_pd(a, _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0), b);
    const __m512d t2 = _mm512_permutex2var_pd(a, _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0), b);
    out[0] = _mm512_permutex2var_pd(t0, _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 10, 13), c);
    out[1] = _mm512_permutex2var_pd(t1, _mm512_setr_epi64(0, 1, 2, 3, 4, 8, 11, 14), c);
    out[2] = _mm512_permutex2var_pd(t2, _mm512_setr_epi64(0, 1, 2, 3, 4, 9, 12, 15), c);
  }
}

template <int D>
GRANPIPE_AVX512 void sums(const double* x, const double* v, std::size_t n,
                          detail::VelocityFitSums<D>& s) {
  s = {};
  s.n = n;
  if (!n) return;
  __m512d x0[D], v0[D], sx[D], sv[D], sxx[D][D], svx[D][D];
  __m512d svv = _mm512_setzero_pd();
  for (int a = 0; a < D; ++a) {
    s.x0(a) = x[a];
    s.v0(a) = v[a];
    x0[a] = _mm512_set1_pd(x[a]);
    v0[a] = _mm512_set1_pd(v[a]);
    sx[a] = sv[a] = _mm512_setzero_pd();
    for (int b = 0; b < D; ++b) sxx[a][b] = svx[a][b] = _mm512_setzero_pd();
  }
  // Rows not in the batch (its tail) have mask bits 0: their offsets are zero.
  auto add = [&](const double* xr, const double* vr, __mmask8 rows) GRANPIPE_AVX512 {
    __m512d dx[D], dv[D];
    components<D>(xr, dx);
    components<D>(vr, dv);
    for (int a = 0; a < D; ++a) {
      dx[a] = _mm512_maskz_sub_pd(rows, dx[a], x0[a]);
      dv[a] = _mm512_maskz_sub_pd(rows, dv[a], v0[a]);
    }
    for (int a = 0; a < D; ++a) {
      sx[a] = _mm512_add_pd(sx[a], dx[a]);
      sv[a] = _mm512_add_pd(sv[a], dv[a]);
      svv = _mm512_fmadd_pd(dv[a], dv[a], svv);
      for (int b = a; b < D; ++b) sxx[a][b] = _mm512_fmadd_pd(dx[a], dx[b], sxx[a][b]);
      for (int b = 0; b < D; ++b) svx[a][b] = _mm512_fmadd_pd(dv[a], dx[b], svx[a][b]);
    }
  };
  std::size_t r = 0;
  for (; r + 8 <= n; r += 8) add(x + r * D, v + r * D, 0xFF);
  if (r < n) {
    alignas(64) double tx[8 * D] = {}, tv[8 * D] = {};
    std::memcpy(tx, x + r * D, (n - r) * D * sizeof(double));
    std::memcpy(tv, v + r * D, (n - r) * D * sizeof(double));
    add(tx, tv, static_cast<__mmask8>((1u << (n - r)) - 1));
  }
  for (int a = 0; a < D; ++a) {
    s.sx(a) = _mm512_reduce_add_pd(sx[a]);
    s.sv(a) = _mm512_reduce_add_pd(sv[a]);
    for (int b = 0; b < D; ++b) {
      s.sxx(a, b) = _mm512_reduce_add_pd(a <= b ? sxx[a][b] : sxx[b][a]);
      s.svx(a, b) = _mm512_reduce_add_pd(svx[a][b]);
    }
  }
  s.svv = _mm512_reduce_add_pd(svv);
}

}  // namespace

void fit_sums_avx512(const double* x, const double* v, std::size_t n,
                     detail::VelocityFitSums<2>& out) {
  sums<2>(x, v, n, out);
}
void fit_sums_avx512(const double* x, const double* v, std::size_t n,
                     detail::VelocityFitSums<3>& out) {
  sums<3>(x, v, n, out);
}

}  // namespace granpipe::io
#endif
