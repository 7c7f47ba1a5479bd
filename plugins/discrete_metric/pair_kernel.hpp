// What discrete_metric computes for one pair (s, t) at distance rho, in two forms that give
// the same bits: pair_reference, one pair at a time through the SDK (Cell::min_image,
// stats::heterogeneity), and evaluate_pairs, a chunk's gathered pairs column by column in a
// loop without branches or calls, which the compiler vectorises. The loop keeps the SDK's
// order of operations, and hands to pair_reference the pairs where the SDK takes another
// path (components beyond 2^±250, NaN, |fractional coordinate| beyond 2^30) or where it
// does not follow (within 1e-9 of a theta edge; every pair with normalisation: magnitudes or
// more than ThetaBins::kMaxVectorBins bins).
#pragma once

#include "pair_columns.hpp"
#include "theta_bins.hpp"

#include <granpipe/cell.hpp>
#include <granpipe/stats.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

// The pair loop once per x86 vector width, chosen at load time by the CPU (GCC's function
// multiversioning): 8 pairs a step with AVX-512, 4 with AVX2, 2 with the baseline's SSE2.
// Without contraction into FMA (-ffp-contract=off for this plugin) every width gives the
// baseline's bits.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define GRANPIPE_VECTOR_WIDTHS __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define GRANPIPE_VECTOR_WIDTHS
#endif

// (Clang does not vectorise this loop with or without its own pragma, and warns when asked.)
#if defined(__GNUC__) && !defined(__clang__)
#define GRANPIPE_IVDEP _Pragma("GCC ivdep")
#else
#define GRANPIPE_IVDEP
#endif

namespace granpipe::plugins {

/// What every pair of a frame shares.
template <int D>
struct PairFrame {
  using M = Eigen::Matrix<double, D, D>;
  const Cell* cell;
  M L;   ///< the mean velocity gradient L-bar
  M hL;  ///< L-bar h: the velocity of one image step
  M h, hinv;
  std::array<bool, D> periodic;
  double ill_bound2;  ///< |L-bar l|^2 below it times |l|^2: ill-conditioned
  double L_norm;
  bool by_magnitudes;
  const ThetaBins* theta;  ///< 2D

  PairFrame(const Cell& c, const M& Lbar, bool magnitudes, const ThetaBins& bins)
      : cell(&c),
        L(Lbar),
        hL(Lbar * c.h().topLeftCorner<D, D>()),
        h(c.h().topLeftCorner<D, D>()),
        hinv(c.h_inverse().topLeftCorner<D, D>()),
        ill_bound2(0.01 * Lbar.norm() * Lbar.norm()),
        L_norm(Lbar.norm()),
        by_magnitudes(magnitudes),
        theta(&bins) {
    for (int a = 0; a < D; ++a) periodic[a] = c.periodic(a);
  }
};

/// One pair's values.
struct PairValue {
  double par, perp, align, length;
  bool ill;
  double normal, tangential, normal_mf, tangential_mf;  // 2D: over |l|, by the pair angle
  int bin;                                              // 2D: the theta bin
};

/// The pair with l already its image's separation (l = x_t + h S - x_s):
/// v-hat = v_t + L-bar h S - v_s against L-bar l.
template <int D>
PairValue pair_value(const PairFrame<D>& f, const Eigen::Matrix<double, D, 1>& l,
                     const Eigen::Matrix<int, D, 1>& S, const Eigen::Matrix<double, D, 1>& vt,
                     const Eigen::Matrix<double, D, 1>& vs) {
  using V = Eigen::Matrix<double, D, 1>;
  const V vhat = vt + f.hL * S.template cast<double>() - vs;
  const V m = f.L * l;
  const double len2 = l.squaredNorm(), len = std::sqrt(len2);
  stats::Heterogeneity h = stats::heterogeneity(vhat, m);
  if (f.by_magnitudes) {
    const double scale = f.L_norm * len;
    const double mm = m.squaredNorm();
    h.par = vhat.dot(m) / (scale * scale);
    h.perp = (mm > 0 ? V(vhat - (vhat.dot(m) / mm) * m) : vhat).norm() / scale;
  }
  PairValue p{h.par, h.perp, h.align, len, m.squaredNorm() < f.ill_bound2 * len2, 0, 0, 0, 0, 0};
  if constexpr (D == 2) {
    const double inv_len = 1.0 / len;
    const V tang(-l[1], l[0]);  // eta turned +90 degrees, times |l|
    p.normal = vhat.dot(l) * inv_len;
    p.tangential = vhat.dot(tang) * inv_len;
    p.normal_mf = m.dot(l) * inv_len;
    p.tangential_mf = m.dot(tang) * inv_len;
    p.bin = f.theta->bin(l[0], l[1]);
  }
  return p;
}

/// The pair from its raw separation l = x_t - x_s: l's minimum image first.
template <int D>
PairValue pair_reference(const PairFrame<D>& f, Eigen::Matrix<double, D, 1> l,
                         const Eigen::Matrix<double, D, 1>& vt,
                         const Eigen::Matrix<double, D, 1>& vs) {
  const auto S = f.cell->template min_image<D>(l);
  return pair_value<D>(f, l, S, vt, vs);
}

/// The values of a chunk's pairs at one rho, column by column.
struct PairResults {
  std::vector<double> par, perp, align, length;
  std::vector<double> normal, tangential, normal_mf, tangential_mf;  // 2D
  // Doubles, as the loop's other lanes are: the vectoriser does not narrow its masks.
  std::vector<double> bin;    ///< 2D: the theta bin
  std::vector<double> ill;    ///< 1: ill-conditioned
  std::vector<double> apart;  ///< scratch, 1: handed to pair_reference
  void resize(std::size_t n) {
    if (par.size() >= n) return;
    for (auto* v : {&par, &perp, &align, &length, &normal, &tangential, &normal_mf, &tangential_mf})
      v->resize(n);
    for (auto* v : {&bin, &ill, &apart}) v->resize(n);
  }
  void set(std::size_t i, const PairValue& p) {
    par[i] = p.par;
    perp[i] = p.perp;
    align[i] = p.align;
    length[i] = p.length;
    ill[i] = p.ill ? 1.0 : 0.0;
    normal[i] = p.normal;
    tangential[i] = p.tangential;
    normal_mf[i] = p.normal_mf;
    tangential_mf[i] = p.tangential_mf;
    bin[i] = p.bin;
  }
};

/// out[i] = pair_reference(in's pair i) for i < in.size, bit for bit.
template <int D>
GRANPIPE_VECTOR_WIDTHS void evaluate_pairs(const PairFrame<D>& f, const PairColumns<D>& in,
                                           PairResults& out) {
  const std::size_t n = in.size;
  out.resize(n);
  constexpr double lo = 0x1p-250, hi = 0x1p250, nan = stats::kNaN;
  // Round to nearest even by the 2^52 + 2^51 trick (SSE2 has no vectorised nearbyint):
  // nearbyint itself for |s| < 2^51 in the default rounding mode.
  constexpr double round_magic = 0x1.8p52, frac_bound = 0x1p30;
  // Per axis as named pointers, not an array of them, which the vectoriser reads as a load.
  const auto axis = [](const std::array<std::vector<double>, D>& c, int a) {
    return c[static_cast<std::size_t>(std::min(a, D - 1))].data();
  };
  const double *const l0 = axis(in.l, 0), *const l1 = axis(in.l, 1), *const l2 = axis(in.l, 2);
  const double *const vt0 = axis(in.vt, 0), *const vt1 = axis(in.vt, 1),
                      *const vt2 = axis(in.vt, 2);
  const double *const vs0 = axis(in.vs, 0), *const vs1 = axis(in.vs, 1),
                      *const vs2 = axis(in.vs, 2);
  const auto pick = [](int a, const double* p0, const double* p1, const double* p2) {
    return a == 0 ? p0 : a == 1 ? p1 : p2;
  };
  double* __restrict par = out.par.data();
  double* __restrict perp = out.perp.data();
  double* __restrict align = out.align.data();
  double* __restrict length = out.length.data();
  double* __restrict ill = out.ill.data();
  double* __restrict apart = out.apart.data();
  double* __restrict normal = out.normal.data();
  double* __restrict tangential = out.tangential.data();
  double* __restrict normal_mf = out.normal_mf.data();
  double* __restrict tangential_mf = out.tangential_mf.data();
  double* __restrict bin = out.bin.data();
  // The theta edges; those beyond the bins at +inf, which no pair reaches or nears.
  double tan_edge[ThetaBins::kMaxVectorBins];
  const int bins = D == 2 ? f.theta->bins() : 1;
  const bool vector_bins = D == 2 && bins <= ThetaBins::kMaxVectorBins;
  for (int e = 1; e < ThetaBins::kMaxVectorBins; ++e)
    tan_edge[e] = e < bins ? f.theta->tan_edge(e) : std::numeric_limits<double>::infinity();
  double periodic[D];  // 1 or 0: a select the loop can vectorise
  for (int a = 0; a < D; ++a) periodic[a] = f.periodic[a] ? 1.0 : 0.0;
  const auto& L = f.L;
  const auto& hL = f.hL;
  const auto& h = f.h;
  const auto& hinv = f.hinv;
  const double ill_bound2 = f.ill_bound2;

  // No pair's columns overlap another's, nor the results the inputs: without the vectoriser
  // gives up on the run-time alias checks it would need (more than ten).
  GRANPIPE_IVDEP
  for (std::size_t i = 0; i < n; ++i) {
    double x[D], S[D], vh[D], m[D];
    for (int a = 0; a < D; ++a) x[a] = pick(a, l0, l1, l2)[i];
    // The minimum image, as Cell::min_image: s = h^-1 l, S = -round(s), l += h S.
    bool far = false;
    for (int a = 0; a < D; ++a) {
      double s = hinv(a, 0) * x[0];
      for (int b = 1; b < D; ++b) s = s + hinv(a, b) * x[b];
      far = far | !(std::abs(s) < frac_bound);
      const double r = (s + round_magic) - round_magic;
      S[a] = periodic[a] != 0.0 ? 0.0 - r : 0.0;
    }
    for (int a = 0; a < D; ++a) {
      double d = h(a, 0) * S[0];
      for (int b = 1; b < D; ++b) d = d + h(a, b) * S[b];
      x[a] = x[a] + d;
    }
    for (int a = 0; a < D; ++a) {
      double d = hL(a, 0) * S[0];
      for (int b = 1; b < D; ++b) d = d + hL(a, b) * S[b];
      vh[a] = (pick(a, vt0, vt1, vt2)[i] + d) - pick(a, vs0, vs1, vs2)[i];
    }
    for (int a = 0; a < D; ++a) {
      double d = L(a, 0) * x[0];
      for (int b = 1; b < D; ++b) d = d + L(a, b) * x[b];
      m[a] = d;
    }
    // stats::heterogeneity's common path.
    double smax = 0.0, tmax = 0.0, aa = 0.0, bb = 0.0, ab = 0.0, len2 = 0.0;
    for (int a = 0; a < D; ++a) {
      const double sa = std::abs(vh[a]), ta = std::abs(m[a]);
      smax = sa > smax ? sa : smax;
      tmax = ta > tmax ? ta : tmax;
    }
    aa = vh[0] * vh[0];
    bb = m[0] * m[0];
    ab = vh[0] * m[0];
    len2 = x[0] * x[0];
    for (int a = 1; a < D; ++a) {
      aa = aa + vh[a] * vh[a];
      bb = bb + m[a] * m[a];
      ab = ab + vh[a] * m[a];
      len2 = len2 + x[a] * x[a];
    }
    // NaN anywhere (aa or bb NaN) or out of range: pair_reference decides.
    // Bitwise | and &, not || and &&: no branch in the loop.
    const bool odd = far | !((tmax >= lo) & (tmax <= hi)) | !(smax <= hi) |
                     ((smax != 0.0) & (smax < lo)) | !(aa == aa) | !(bb == bb) | !(len2 == len2);
    const double inv_bb = 1.0 / bb;
    const double p = ab * inv_bb;
    double r2 = 0.0;
    for (int a = 0; a < D; ++a) {
      const double d = vh[a] - p * m[a];
      r2 = a == 0 ? d * d : r2 + d * d;
    }
    const double c = ab / std::sqrt(aa * bb);
    const double cl = c < -1.0 ? -1.0 : (1.0 < c ? 1.0 : c);  // std::clamp(c, -1, 1)
    const double len = std::sqrt(len2);
    par[i] = p;
    perp[i] = std::sqrt(r2 * inv_bb);
    align[i] = smax > 0.0 ? cl : nan;
    length[i] = len;
    ill[i] = bb < ill_bound2 * len2 ? 1.0 : 0.0;
    apart[i] = odd ? 1.0 : 0.0;
    if constexpr (D == 2) {
      const double inv_len = 1.0 / len;
      normal[i] = (vh[0] * x[0] + vh[1] * x[1]) * inv_len;
      tangential[i] = (vh[0] * -x[1] + vh[1] * x[0]) * inv_len;
      normal_mf[i] = (m[0] * x[0] + m[1] * x[1]) * inv_len;
      tangential_mf[i] = (m[0] * -x[1] + m[1] * x[0]) * inv_len;
      // ThetaBins::bin without its atan2: the edges passed, and -1 within 1e-9 of an edge
      // (pair_reference's then). Near any edge is near one of the two about the bin, since
      // the edges are in order.
      const double ax = std::abs(x[0]), ay = std::abs(x[1]);
      double b = 0.0;
      bool near = false;
      for (int e = 1; e < ThetaBins::kMaxVectorBins; ++e) {
        b += ay >= tan_edge[e] * ax ? 1.0 : 0.0;
        near = near | (std::abs(ay - tan_edge[e] * ax) <= 1e-9 * ay);
      }
      bin[i] = near ? -1.0 : b;
    }
  }
  using Vec = Eigen::Matrix<double, D, 1>;
  for (std::size_t i = 0; i < n; ++i) {
    if (apart[i] == 0.0 && !f.by_magnitudes && (D != 2 || (vector_bins && bin[i] >= 0.0))) continue;
    Vec x, a, b;
    for (int k = 0; k < D; ++k) {
      x[k] = in.l[k][i];
      a[k] = in.vt[k][i];
      b[k] = in.vs[k][i];
    }
    out.set(i, pair_reference<D>(f, x, a, b));
  }
}

}  // namespace granpipe::plugins
