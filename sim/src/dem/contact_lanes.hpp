// The contact law over a block of pairs at once, column by column: what System's force pass
// computes for each touching pair, in a loop without branches or calls that the compiler
// vectorises (8 pairs a step with AVX-512). It keeps contact_force's order of operations
// (contact_law.hpp, the reference, which a single contact and the tests still use), so the
// two give the same bits: the force pass stages each pair's inputs into the block in pair
// order, this computes the law, and the pass then adds the forces and the sums in pair order
// as before.
#pragma once

#include <cstddef>

#include "granpipe_sim/dem/material.hpp"

namespace granpipe::sim::dem {

/// A block of pairs within reach (squared distance below (ri + rj)^2 and not 0), one column
/// per quantity. In: branch to mj, and xi; out: on_j to norm, and xi updated in place;
/// `pair` is the caller's (the law neither reads nor writes it).
template <int D>
struct ContactLanes {
  static constexpr int kSpin = D == 2 ? 1 : 3;
  /// Small enough that a block's columns stay in the L1 cache between staging, the law and
  /// the sums (3D: about 19 KB).
  static constexpr int kCapacity = 64;
  int count = 0;
  // In.
  double branch[D][kCapacity];  ///< from i's centre to j's image
  double ui[D][kCapacity], uj[D][kCapacity];
  double wi[kSpin][kCapacity], wj[kSpin][kCapacity];
  double d2[kCapacity], ri[kCapacity], rj[kCapacity], mi[kCapacity], mj[kCapacity];
  // In and out: the tangential history.
  double xi[D][kCapacity];
  // Out.
  double on_j[D][kCapacity];   ///< the force i exerts on j
  double c[kSpin][kCapacity];  ///< n x on_j: the torques are the lever arms times it
  double arm_i[kCapacity], arm_j[kCapacity];
  double overlap[kCapacity];    ///< <= 0 (rounding at the reach): not touching, no force
  double stiffness[kCapacity];  ///< the normal tangent stiffness
  double energy[kCapacity];     ///< the normal spring's elastic energy
  double norm[kCapacity];       ///< |on_j|, when LaneLaw::norms (the unbalance's sums)
  std::size_t pair[kCapacity];  ///< the pair's index in the list (for the caller)
};

/// What every pair of a force pass shares.
struct LaneLaw {
  bool hertz = false;
  bool dashpots = false;  ///< Material::has_dashpots(): m_eff is needed
  bool norms = false;     ///< ContactLanes::norm wanted
  double kn = 0, kt = 0, mu = 0, dt = 0;
  double gn = 0, gt = 0;  ///< linear law's damping ratios
  /// The cell's velocity gradient (its top-left D x D): L branch is the field at j's image.
  double L[3][3] = {};
  HertzConstants hz;
};

/// Whether contact_lanes computes this law (not a linear one without a tangential spring,
/// kt = 0, which the force pass leaves to contact_force).
bool contact_lanes_cover(const LaneLaw& law);
/// The law for lanes [0, b.count): contact_force(...) of each, bit for bit, for a law it
/// covers with finite positive masses (a dashpot the law lacks adds gamma 0 times the
/// square root of k m_eff).
void contact_lanes(ContactLanes<2>& b, const LaneLaw& law);
void contact_lanes(ContactLanes<3>& b, const LaneLaw& law);

}  // namespace granpipe::sim::dem
