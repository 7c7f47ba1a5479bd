#include "contact_lanes.hpp"
#include "vector_widths.hpp"

#include <cmath>

namespace granpipe::sim::dem {

namespace {

// Each line below is one of contact_force's (contact_law.hpp) or pair_force's (system.cpp),
// in their order of operations, its branches as selects: a lane computes both sides and
// keeps the one the reference would take (what the other side computes, an infinity or a
// NaN, is dropped).
template <int D, bool kHertz, bool kDashpots, bool kNorm>
GRANPIPE_VECTOR_WIDTHS void lanes(ContactLanes<D>& b, const LaneLaw& law) {
  const int count = b.count;
  const double kn_linear = law.kn, kt_linear = law.kt, mu = law.mu, dt = law.dt;
  // The damping's coefficients: 0 for a dashpot the law lacks, which then adds 0 (the
  // reference's test `coefficient > 0 ?` is not a per-lane one, and would not vectorise).
  const double two_gn = law.gn > 0 ? 2.0 * law.gn : 0.0, two_gt = law.gt > 0 ? 2.0 * law.gt : 0.0;
  const double y_eff = law.hz.y_eff, g_eff = law.hz.g_eff;
  double L[D][D];
  for (int a = 0; a < D; ++a)
    for (int q = 0; q < D; ++q) L[a][q] = law.L[a][q];
  const double nd = law.hz.normal_damping > 0 ? law.hz.normal_damping : 0.0,
               td = law.hz.tangential_damping > 0 ? law.hz.tangential_damping : 0.0;
  // Every column by a pointer of its own, none aliasing another (the vectoriser does not
  // take a struct's arrays for independent columns).
  constexpr int C = ContactLanes<D>::kCapacity;
  using In = const double(*__restrict)[C];
  using Out = double(*__restrict)[C];
  In branch_ = b.branch, ui_ = b.ui, uj_ = b.uj, wi_ = b.wi, wj_ = b.wj;
  Out xi_ = b.xi, on_j_ = b.on_j, c_ = b.c;
  using InLane = const double* __restrict;
  using OutLane = double* __restrict;
  InLane d2_ = b.d2, ri_ = b.ri, rj_ = b.rj, mi_ = b.mi, mj_ = b.mj;
  OutLane arm_i_ = b.arm_i, arm_j_ = b.arm_j, overlap_ = b.overlap, stiffness_ = b.stiffness,
          energy_ = b.energy, norm_ = b.norm;
  GRANPIPE_IVDEP
  for (int e = 0; e < count; ++e) {
    const double ri = ri_[e], rj = rj_[e];
    const double reach = ri + rj;
    const double dist = std::sqrt(d2_[e]);
    double n[D];
    const double inv = 1.0 / dist;
    for (int a = 0; a < D; ++a) n[a] = branch_[a][e] * inv;
    const double inset = kHertz ? 0.5 * (reach - dist) : 0.0;
    const double arm_i = kHertz ? ri - inset : ri, arm_j = kHertz ? rj - inset : rj;
    // The contact points' velocities.
    double v[D];
    {
      double pi[D], pj[D], sci[D], scj[D];
      for (int a = 0; a < D; ++a) {
        pi[a] = arm_i * n[a];
        pj[a] = -arm_j * n[a];
      }
      if constexpr (D == 2) {
        sci[0] = -wi_[0][e] * pi[1];
        sci[1] = wi_[0][e] * pi[0];
        scj[0] = -wj_[0][e] * pj[1];
        scj[1] = wj_[0][e] * pj[0];
      } else {
        const double wi0 = wi_[0][e], wi1 = wi_[1][e], wi2 = wi_[2][e];
        const double wj0 = wj_[0][e], wj1 = wj_[1][e], wj2 = wj_[2][e];
        sci[0] = wi1 * pi[2] - wi2 * pi[1];
        sci[1] = wi2 * pi[0] - wi0 * pi[2];
        sci[2] = wi0 * pi[1] - wi1 * pi[0];
        scj[0] = wj1 * pj[2] - wj2 * pj[1];
        scj[1] = wj2 * pj[0] - wj0 * pj[2];
        scj[2] = wj0 * pj[1] - wj1 * pj[0];
      }
      for (int a = 0; a < D; ++a) {
        // (L branch)[a], in the order of Eigen's product of a fixed-size matrix and vector.
        double lb = L[a][0] * branch_[0][e];
        for (int q = 1; q < D; ++q) lb += L[a][q] * branch_[q][e];
        v[a] = ((uj_[a][e] + scj[a]) - (ui_[a][e] + sci[a])) + lb;
      }
    }
    const double m_eff = kDashpots ? mi_[e] * mj_[e] / (mi_[e] + mj_[e]) : 0.0;
    // contact_force.
    const double overlap = ri + rj - dist;
    // `overlap <= 0 || dist == 0` returns no force (dist > 0: the caller stages d2 > 0 only;
    // a NaN goes on, as in the reference).
    const bool touching = !(overlap <= 0);
    double kn, kt, stiffness, energy, gamma_n, gamma_t;
    if constexpr (kHertz) {
      const double root = std::sqrt(ri * rj / (ri + rj) * overlap);
      kn = 4.0 / 3.0 * y_eff * root;
      kt = 8.0 * g_eff * root;
      stiffness = 1.5 * kn;
      energy = 0.4 * kn * overlap * overlap;
      gamma_n = kDashpots ? nd * std::sqrt(stiffness * m_eff) : 0.0;
      gamma_t = kDashpots ? td * std::sqrt(kt * m_eff) : 0.0;
    } else {
      kn = kn_linear;
      kt = kt_linear;
      stiffness = kn;
      energy = 0.5 * kn * overlap * overlap;
      gamma_n = kDashpots ? two_gn * std::sqrt(kn * m_eff) : 0.0;
      gamma_t = kDashpots ? two_gt * std::sqrt(kt * m_eff) : 0.0;
    }
    double vn = v[0] * n[0];
    for (int a = 1; a < D; ++a) vn += v[a] * n[a];
    double fn = kn * overlap;
    fn = gamma_n > 0 ? fn - gamma_n * vn : fn;
    const double fn_pos = fn < 0.0 ? 0.0 : fn;  // std::max(fn, 0.0), NaN kept
    const double cap = mu * fn_pos;
    const bool friction = cap > 0;
    // The tangential history, kept in the tangent plane at its length, then integrated.
    double vt[D], x[D], xr[D];
    for (int a = 0; a < D; ++a) {
      vt[a] = v[a] - vn * n[a];
      x[a] = xi_[a][e];
    }
    double len2 = x[0] * x[0];
    for (int a = 1; a < D; ++a) len2 += x[a] * x[a];
    double along = x[0] * n[0];
    for (int a = 1; a < D; ++a) along += x[a] * n[a];
    for (int a = 0; a < D; ++a) xr[a] = x[a] - along * n[a];
    double l2 = xr[0] * xr[0];
    for (int a = 1; a < D; ++a) l2 += xr[a] * xr[a];
    const double keep = std::sqrt(len2 / l2);
    for (int a = 0; a < D; ++a) {
      const double turned = l2 > 0 ? xr[a] * keep : xr[a];
      x[a] = (len2 > 0 ? turned : x[a]) + vt[a] * dt;
    }
    double ft[D];
    for (int a = 0; a < D; ++a) ft[a] = -kt * x[a] - gamma_t * vt[a];
    double f2 = ft[0] * ft[0];
    for (int a = 1; a < D; ++a) f2 += ft[a] * ft[a];
    const bool sliding = f2 > cap * cap;
    const double capped = cap / std::sqrt(f2);
    for (int a = 0; a < D; ++a) {
      const double slid = ft[a] * capped;
      // A slipping spring is set back to what the capped force implies.
      // (The linear law's kt > 0 here: see contact_lanes_cover.)
      const double x_slid = !kHertz || kt > 0 ? -(slid + gamma_t * vt[a]) / kt : 0.0;
      ft[a] = sliding ? slid : ft[a];
      x[a] = sliding ? x_slid : x[a];
    }
    double on_j[D];
    for (int a = 0; a < D; ++a) {
      const double with_friction = fn_pos * n[a] + ft[a];
      const double without = fn_pos * n[a];
      on_j[a] = touching ? (friction ? with_friction : without) : 0.0;
      on_j_[a][e] = on_j[a];
      xi_[a][e] = touching && friction ? x[a] : 0.0;
    }
    // pair_force: one cross product for both torques.
    if constexpr (D == 2) {
      c_[0][e] = n[0] * on_j[1] - n[1] * on_j[0];
    } else {
      c_[0][e] = n[1] * on_j[2] - n[2] * on_j[1];
      c_[1][e] = n[2] * on_j[0] - n[0] * on_j[2];
      c_[2][e] = n[0] * on_j[1] - n[1] * on_j[0];
    }
    arm_i_[e] = arm_i;
    arm_j_[e] = arm_j;
    overlap_[e] = overlap;
    stiffness_[e] = stiffness;
    energy_[e] = energy;
    if constexpr (kNorm) {
      double on2 = on_j[0] * on_j[0];
      for (int a = 1; a < D; ++a) on2 += on_j[a] * on_j[a];
      norm_[e] = std::sqrt(on2);
    }
  }
}

template <int D, bool kNorm>
void dispatch_law(ContactLanes<D>& b, const LaneLaw& law) {
  if (law.hertz)
    law.dashpots ? lanes<D, true, true, kNorm>(b, law) : lanes<D, true, false, kNorm>(b, law);
  else
    law.dashpots ? lanes<D, false, true, kNorm>(b, law) : lanes<D, false, false, kNorm>(b, law);
}

template <int D>
void dispatch(ContactLanes<D>& b, const LaneLaw& law) {
  if (law.norms)
    dispatch_law<D, true>(b, law);
  else
    dispatch_law<D, false>(b, law);
}

}  // namespace

bool contact_lanes_cover(const LaneLaw& law) {
  return law.hertz || law.kt > 0;
}

void contact_lanes(ContactLanes<2>& b, const LaneLaw& law) {
  dispatch(b, law);
}
void contact_lanes(ContactLanes<3>& b, const LaneLaw& law) {
  dispatch(b, law);
}

}  // namespace granpipe::sim::dem
