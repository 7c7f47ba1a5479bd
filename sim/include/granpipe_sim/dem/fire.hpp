// FIRE (Bitzek et al., PRL 97, 170201, 2006) as a stage's relaxation (a compaction's, a
// quasi-static loading's): before each of the DEM's steps, the velocities are turned towards
// the forces while the power P = F.v stays positive, and the step grows; the motion is stopped
// and the step cut when P turns negative.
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

/// FIRE's next step: its length (at most dt_max, cut by half on every negative P) and the
/// mixing of the velocities (translation only, by the global norms) that System::step applies
/// before its kick. `fire.dt` 0 starts it at dt_max / 10. The sums come from the system
/// (tracked in its force pass with set_track_power).
struct FireStep {
  double dt = 0;
  VelocityMix mix;
};

template <int D>
FireStep fire_step(const System<D>& s, FireState& fire, double dt_max) {
  constexpr double kIncrease = 1.1, kDecrease = 0.5, kAlpha0 = 0.1, kAlphaShrink = 0.99;
  constexpr std::int64_t kDelay = 5;
  if (!(fire.dt > 0)) fire = {dt_max / 10, kAlpha0, 0};
  const PowerSums p = s.power_sums();
  VelocityMix mix;
  if (p.power > 0) {
    mix.kind = VelocityMix::Kind::kMix;
    mix.keep = 1 - fire.alpha;
    mix.scale = p.ff > 0 ? fire.alpha * std::sqrt(p.vv / p.ff) : 0.0;
    if (++fire.positive > kDelay) {
      fire.dt = std::min(fire.dt * kIncrease, dt_max);
      fire.alpha *= kAlphaShrink;
    }
  } else {
    fire.positive = 0;
    fire.dt *= kDecrease;
    fire.alpha = kAlpha0;
    mix.kind = VelocityMix::Kind::kStop;
  }
  return {fire.dt, mix};
}

}  // namespace granpipe::sim::dem
