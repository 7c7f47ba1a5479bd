// One contact's force: the linear spring-dashpot law with Coulomb friction and tangential
// history (see Material). A pure function of the pair's geometry and motion, so that it is
// testable alone and the same in 2D and 3D.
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
  bool sliding = false;
};

/// @param xi  the tangential spring displacement (history), updated in place; reset to 0 when
///            the pair does not touch
template <int D>
[[gnu::always_inline]] inline ContactForce<D> contact_force(const ContactKinematics<D>& k,
                                                            Vec<D>& xi, double dt,
                                                            const Material& m) {
  // The hot loop of a run: square roots and divisions are kept to those the law needs (a
  // frictionless or non-sliding contact takes no norm of its tangential force).
  ContactForce<D> out;
  const double dist = k.dist >= 0 ? k.dist : k.branch.norm();
  out.overlap = k.ri + k.rj - dist;
  if (out.overlap <= 0 || dist == 0) {
    xi.setZero();
    return out;
  }
  const Vec<D> n = k.branch * (1.0 / dist);
  out.normal = n;
  const double vn = k.v_rel.dot(n);  // > 0: separating
  double fn = m.kn * out.overlap;
  if (m.gn > 0) fn -= 2.0 * m.gn * std::sqrt(m.kn * k.m_eff) * vn;
  // A dashpot may not pull: the normal force is never attractive.
  const double fn_pos = std::max(fn, 0.0);
  const double cap = m.mu * fn_pos;
  if (!(cap > 0)) {
    // No friction (or no normal force): no tangential force, and nothing to remember.
    xi.setZero();
    out.sliding = m.kt > 0 || m.gt > 0;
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
  const double gt = m.gt > 0 ? 2.0 * m.gt * std::sqrt(m.kt * k.m_eff) : 0.0;
  Vec<D> ft = -m.kt * xi - gt * vt;
  if (const double f2 = ft.squaredNorm(); f2 > cap * cap) {
    out.sliding = true;
    ft *= cap / std::sqrt(f2);
    // The spring is set back to what the capped force implies (it slips).
    xi = m.kt > 0 ? Vec<D>(-(ft + gt * vt) / m.kt) : Vec<D>(Vec<D>::Zero());
  }
  out.on_j = fn_pos * n + ft;
  return out;
}

}  // namespace granpipe::sim::dem
