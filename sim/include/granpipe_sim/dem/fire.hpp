// FIRE (Bitzek et al., PRL 97, 170201, 2006) as a compaction stage's relaxation: between the
// DEM's own steps, the velocities are turned towards the forces while the power P = F.v stays
// positive, and the step grows; the motion is stopped and the step cut when P turns negative.
// A frictionless packing then comes to rest in far fewer steps than with local damping
// (sim/README.md, "Compaction: damping or FIRE", has the measured table).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "granpipe_sim/dem/system.hpp"

namespace granpipe::sim::dem {

/// FIRE's state between steps (a checkpoint holds it, so a resumed compaction is bit for bit
/// the uninterrupted one). The constants are the paper's.
struct FireState {
  double dt = 0, alpha = 0.1;
  std::int64_t positive = 0;  ///< steps since P was last negative
};

/// Mixes s's velocities (translation and spin, by the global norms of each) for the forces
/// of its current state and returns the step to take: at most dt_max, cut by half on
/// every negative P. `fire.dt` 0 starts it at dt_max / 10.
template <int D>
double fire_mix(System<D>& s, FireState& fire, double dt_max) {
  constexpr double kIncrease = 1.1, kDecrease = 0.5, kAlpha0 = 0.1, kAlphaShrink = 0.99;
  constexpr std::int64_t kDelay = 5;
  if (!(fire.dt > 0)) fire = {dt_max / 10, kAlpha0, 0};
  double power = 0, vv = 0, ff = 0;
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    power += s.f[k].dot(s.u[k]) + s.torque[k].dot(s.w[k]);
    vv += s.u[k].squaredNorm();
    ff += s.f[k].squaredNorm();
  }
  if (power > 0) {
    const double scale = ff > 0 ? fire.alpha * std::sqrt(vv / ff) : 0.0;
    for (std::size_t k = 0; k < s.x.size(); ++k)
      s.u[k] = (1 - fire.alpha) * s.u[k] + scale * s.f[k];
    if (++fire.positive > kDelay) {
      fire.dt = std::min(fire.dt * kIncrease, dt_max);
      fire.alpha *= kAlphaShrink;
    }
  } else {
    fire.positive = 0;
    fire.dt *= kDecrease;
    fire.alpha = kAlpha0;
    for (auto& u : s.u) u.setZero();
    for (auto& w : s.w) w.setZero();
  }
  return fire.dt;
}

}  // namespace granpipe::sim::dem
