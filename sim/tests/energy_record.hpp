// A run's energy record, shared by the DEM's conservation tests (linear and Hertz contacts).
#pragma once

#include <algorithm>
#include <cmath>

#include "granpipe_sim/dem/system.hpp"

namespace granpipe::sim::dem::test {

struct EnergyRecord {
  double worst = 0;         ///< the largest |E - E0| / E0
  double drift = 0;         ///< |mean of the last tenth - mean of the first tenth| / E0
  double most_elastic = 0;  ///< the largest share of E0 the springs held
};

/// Steps `s` and records its total energy, kinetic plus elastic. Leapfrog's velocities are
/// half a step off the positions: the energy at step n uses u(n + 1) = u(n + 1/2) +
/// f(n + 1) dt / 2m.
template <int D>
EnergyRecord energy_record(System<D>& s, double dt, int steps) {
  auto energy = [&] {
    double e = s.elastic_energy();
    for (std::size_t k = 0; k < s.x.size(); ++k)
      e += 0.5 * s.m[k] * (s.u[k] + s.f[k] * dt / (2 * s.m[k])).squaredNorm();
    return e;
  };
  s.compute_forces();
  const double e0 = energy();
  EnergyRecord r;
  double early = 0, late = 0;
  for (int k = 0; k < steps; ++k) {
    s.step(dt);
    const double e = energy();
    r.worst = std::max(r.worst, std::abs(e - e0) / e0);
    r.most_elastic = std::max(r.most_elastic, s.elastic_energy() / e0);
    if (k < steps / 10) early += e / (steps / 10);
    if (k >= steps - steps / 10) late += e / (steps / 10);
  }
  r.drift = std::abs(late - early) / e0;
  return r;
}

}  // namespace granpipe::sim::dem::test
