#include "kick_drift.hpp"
#include "vector_widths.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace granpipe::sim::dem {

namespace {

/// Row a of M times d, in Eigen's order for a row of a fixed-size matrix (what
/// `M.row(a).dot(d)` gave before this loop): m0 d0 + m1 d1 in 2D, m0 d0 + (m1 d1 + m2 d2)
/// in 3D.
template <int D>
inline double row_dot(const double (&m)[D], const double (&d)[D]) {
  if constexpr (D == 2)
    return m[0] * d[0] + m[1] * d[1];
  else
    return m[0] * d[0] + (m[1] * d[1] + m[2] * d[2]);
}

// The conditions the same for every particle (FIRE's mix, damping on, the build's tracking)
// are template parameters: a select on one does not vectorise.
template <int D, MixKind kMix, bool kDamped, bool kTrack>
GRANPIPE_VECTOR_WIDTHS KickDriftSums loop(const KickDrift<D>& k) {
  constexpr int S = D == 2 ? 1 : 3;
  double* __restrict x = k.x;
  double* __restrict u = k.u;
  const double* __restrict f = k.f;
  double* __restrict w = k.w;
  double* __restrict rotation = k.rotation;
  const double* __restrict torque = k.torque;
  const double* __restrict mass = k.m;
  const double* __restrict inertia = k.inertia;
  const double* __restrict radius = k.r;
  const double* __restrict x0 = k.x_at_build;
  double M[D][D], F[D][D], origin[D];
  for (int a = 0; a < D; ++a) {
    origin[a] = k.origin[a];
    for (int b = 0; b < D; ++b) {
      M[a][b] = k.M(a, b);
      F[a][b] = k.F(a, b);
    }
  }
  const double dt = k.dt, alpha = k.alpha, keep = k.keep, scale = k.scale;
  // Local damping: each component reduced by alpha |force| against the motion (the sign by
  // copysign); a body at rest is not damped.
  const auto damped = [alpha](double force, double vel) {
    return kDamped && vel != 0 ? force - alpha * std::copysign(std::abs(force), vel) : force;
  };
  std::int64_t largest_bits = 0, worst_bits = 0, rmax_bits = 0;  // +0's pattern
  int nan = 0;
  GRANPIPE_IVDEP
  for (std::size_t p = k.lo; p < k.hi; ++p) {
    const double dt_m = dt / mass[p], dt_i = dt / inertia[p];  // a division per body, not per axis
    double d[D], d0[D];
    for (int a = 0; a < D; ++a) {
      d[a] = x[D * p + a] - origin[a];
      d0[a] = kTrack ? x0[D * p + a] - origin[a] : 0.0;
    }
    double m2 = 0, off2 = 0;
    for (int a = 0; a < D; ++a) {
      double ua = u[D * p + a];
      if constexpr (kMix == MixKind::kStop) ua = 0;
      if constexpr (kMix == MixKind::kMix) ua = keep * ua + scale * f[D * p + a];
      ua = ua + damped(f[D * p + a], ua) * dt_m;
      u[D * p + a] = ua;
      const double xa = origin[a] + row_dot<D>(M[a], d) + ua * dt;
      x[D * p + a] = xa;
      m2 += ua * ua;
      if constexpr (kTrack) {
        const double off = xa - origin[a] - row_dot<D>(F[a], d0);
        off2 += off * off;
      }
    }
    for (int a = 0; a < S; ++a) {
      double wa = kMix == MixKind::kStop ? 0.0 : w[S * p + a];
      wa += damped(torque[S * p + a], wa) * dt_i;
      w[S * p + a] = wa;
      rotation[S * p + a] += wa * dt;
    }
    // The maxima as integer maxima of the bit patterns, which vectorise (a floating-point
    // maximum does not, for its NaN rules): for values >= +0 the patterns, as signed
    // integers, are in the values' order. NaNs apart: the largest speed is NaN-sticky (a
    // non-finite speed must not compare away), and the displacement skips a NaN, as
    // std::max(worst, NaN) did.
    nan |= m2 != m2;
    largest_bits = std::max(largest_bits, m2 != m2 ? 0 : std::bit_cast<std::int64_t>(m2));
    worst_bits = std::max(worst_bits, off2 != off2 ? 0 : std::bit_cast<std::int64_t>(off2));
    rmax_bits = std::max(rmax_bits, std::bit_cast<std::int64_t>(radius[p]));
  }
  return {nan ? std::numeric_limits<double>::quiet_NaN() : std::bit_cast<double>(largest_bits),
          std::bit_cast<double>(worst_bits), std::bit_cast<double>(rmax_bits)};
}

template <int D, MixKind kMix, bool kDamped>
KickDriftSums with_track(const KickDrift<D>& k) {
  return k.track ? loop<D, kMix, kDamped, true>(k) : loop<D, kMix, kDamped, false>(k);
}

template <int D, MixKind kMix>
KickDriftSums with_damping(const KickDrift<D>& k) {
  return k.alpha > 0 ? with_track<D, kMix, true>(k) : with_track<D, kMix, false>(k);
}

template <int D>
KickDriftSums dispatch(const KickDrift<D>& k) {
  switch (k.mix) {
    case MixKind::kMix:
      return with_damping<D, MixKind::kMix>(k);
    case MixKind::kStop:
      return with_damping<D, MixKind::kStop>(k);
    case MixKind::kNone:
      break;
  }
  return with_damping<D, MixKind::kNone>(k);
}

}  // namespace

KickDriftSums kick_drift(const KickDrift<2>& k) {
  return dispatch(k);
}
KickDriftSums kick_drift(const KickDrift<3>& k) {
  return dispatch(k);
}

}  // namespace granpipe::sim::dem
