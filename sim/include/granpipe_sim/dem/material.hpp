// The contact law and its time scale.
#pragma once

#include <cmath>

namespace granpipe::sim::dem {

/// Linear spring-dashpot contacts with Coulomb friction (Cundall & Strack).
/// Normal force on j: (kn delta - gn vn) n, with delta the overlap and vn the normal approach
/// velocity; tangential: a spring kt on the tangential displacement accumulated since the
/// contact formed (its history), plus gt times the sliding velocity, capped at mu |Fn|.
/// gn, gt are damping ratios (1 = critical for the pair's reduced mass).
struct Material {
  double kn = 1.0;
  double kt = 1.0;  ///< default kt = kn, as the paper
  double mu = 0.5;  ///< friction coefficient
  double gn = 0.0;  ///< normal damping ratio
  double gt = 0.0;  ///< tangential damping ratio
  double density = 1.0;
  /// Local non-viscous damping (Cundall): each force component is reduced by
  /// alpha |f| in the direction of the particle's motion. 0 = off.
  double local_damping = 0.0;
};

/// The critical time step: leapfrog is stable for dt < 2 / omega_max, and the highest
/// frequency of particles of mass m joined by springs k is at most 2 sqrt(k / m) (the
/// zone-boundary mode of a chain), so dt_crit = sqrt(m_min / k_max). A run's step is a
/// fraction of it.
inline double critical_time_step(double k_max, double m_min) {
  return std::sqrt(m_min / k_max);
}

}  // namespace granpipe::sim::dem
