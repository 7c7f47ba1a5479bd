// One contact's force: the linear spring-dashpot or the Hertz-Mindlin law, with Coulomb
// friction and tangential history (see Material). A pure function of the pair's geometry and
// motion, so that it is testable alone and the same in 2D and 3D.
#pragma once

#include <cmath>

#include "granpipe_sim/dem/material.hpp"
#include "granpipe_sim/dem/types.hpp"

namespace granpipe::sim::dem {

template <int D>
struct ContactKinematics {
  Vec<D> branch;     ///< from i's centre to (the image of) j's centre
  double ri, rj;     ///< radii
  Vec<D> v_rel;      ///< velocity of j's contact point minus i's (rotation included)
  double m_eff;      ///< mi mj / (mi + mj)
  double dist = -1;  ///< |branch| when the caller has it (< 0: computed here)
};

template <int D>
struct ContactForce {
  Vec<D> on_j = Vec<D>::Zero();  ///< the force i exerts on j (j pushes i with -on_j)
  Vec<D> normal = Vec<D>::Zero();
  double overlap = 0.0;
  double stiffness = 0.0;  ///< the normal tangent stiffness dFn/d(delta) of the elastic part
  double energy = 0.0;     ///< the elastic energy stored in the normal spring
  bool sliding = false;
};

/// @param xi  the tangential spring displacement (history), updated in place; reset to 0 when
///            the pair does not touch
/// @param hz  hertz_constants(m) for the Hertz model (unused by the linear one)
template <int D>
[[gnu::always_inline]] inline ContactForce<D> contact_force(const ContactKinematics<D>& k,
                                                            Vec<D>& xi, double dt,
                                                            const Material& m,
                                                            const HertzConstants& hz) {
  // The hot loop of a run: square roots and divisions are kept to those the law needs (a
  // frictionless or non-sliding contact takes no norm of its tangential force).
  ContactForce<D> out;
  const double dist = k.dist >= 0 ? k.dist : k.branch.norm();
  out.overlap = k.ri + k.rj - dist;
  if (out.overlap <= 0 || dist == 0) {
    xi.setZero();
    return out;
  }
  // The two models differ only in their stiffnesses and dashpot coefficients.
  double kn, kt, gamma_n, gamma_t;
  if (m.model == ContactModel::kHertz) {
    const double root = std::sqrt(k.ri * k.rj / (k.ri + k.rj) * out.overlap);  // sqrt(R* delta)
    kn = 4.0 / 3.0 * hz.y_eff * root;
    kt = 8.0 * hz.g_eff * root;
    out.stiffness = 1.5 * kn;
    out.energy = 0.4 * kn * out.overlap * out.overlap;  // the integral of kn(delta) delta
    gamma_n = hz.normal_damping > 0 ? hz.normal_damping * std::sqrt(out.stiffness * k.m_eff) : 0.0;
    gamma_t = hz.tangential_damping > 0 ? hz.tangential_damping * std::sqrt(kt * k.m_eff) : 0.0;
  } else {
    kn = m.kn;
    kt = m.kt;
    out.stiffness = kn;
    out.energy = 0.5 * kn * out.overlap * out.overlap;
    gamma_n = m.gn > 0 ? 2.0 * m.gn * std::sqrt(kn * k.m_eff) : 0.0;
    gamma_t = m.gt > 0 ? 2.0 * m.gt * std::sqrt(kt * k.m_eff) : 0.0;
  }
  const Vec<D> n = k.branch * (1.0 / dist);
  out.normal = n;
  const double vn = k.v_rel.dot(n);  // > 0: separating
  double fn = kn * out.overlap;
  if (gamma_n > 0) fn -= gamma_n * vn;
  // A dashpot may not pull: the normal force is never attractive.
  const double fn_pos = std::max(fn, 0.0);
  const double cap = m.mu * fn_pos;
  if (!(cap > 0)) {
    // No friction (or no normal force): no tangential force, and nothing to remember.
    xi.setZero();
    out.sliding = kt > 0 || gamma_t > 0;
    out.on_j = fn_pos * n;
    return out;
  }
  const Vec<D> vt = k.v_rel - vn * n;
  // History: keep it in the current tangent plane (the contact rotates), at its length.
  if (const double len2 = xi.squaredNorm(); len2 > 0) {
    xi -= xi.dot(n) * n;
    if (const double l2 = xi.squaredNorm(); l2 > 0) xi *= std::sqrt(len2 / l2);
  }
  xi += vt * dt;
  Vec<D> ft = -kt * xi - gamma_t * vt;
  if (const double f2 = ft.squaredNorm(); f2 > cap * cap) {
    out.sliding = true;
    ft *= cap / std::sqrt(f2);
    // The spring is set back to what the capped force implies (it slips).
    xi = kt > 0 ? Vec<D>(-(ft + gamma_t * vt) / kt) : Vec<D>(Vec<D>::Zero());
  }
  out.on_j = fn_pos * n + ft;
  return out;
}

/// The same, its Hertz constants computed on the call (for a single contact; a force pass
/// computes them once).
template <int D>
inline ContactForce<D> contact_force(const ContactKinematics<D>& k, Vec<D>& xi, double dt,
                                     const Material& m) {
  return contact_force(k, xi, dt, m,
                       m.model == ContactModel::kHertz ? hertz_constants(m) : HertzConstants{});
}

}  // namespace granpipe::sim::dem
