// The contact law and its time scale.
#pragma once

#include <cmath>

namespace granpipe::sim::dem {

enum class ContactModel {
  kLinear,  ///< spring-dashpot: kn, kt, gn, gt
  kHertz,   ///< Hertz-Mindlin: youngs_modulus, poisson_ratio, restitution
};

/// Contacts with Coulomb friction and tangential history, in one of two models.
///
/// Linear (Cundall & Strack): normal force on j (kn delta - gamma_n vn) n, with delta the
/// overlap and vn the normal approach velocity; tangential: a spring kt on the tangential
/// displacement accumulated since the contact formed (its history), plus gamma_t times the
/// sliding velocity, capped at mu |Fn|. gn, gt are damping ratios (1 = critical for the
/// pair's reduced mass m*): gamma = 2 g sqrt(k m*).
///
/// Hertz-Mindlin, LIGGGHTS's `model hertz tangential history` (two spheres of one material):
/// the same history and cap with stiffnesses that grow with the contact's size,
///   kn = 4/3 Y* sqrt(R* delta) (so Fn = 4/3 Y* sqrt(R*) delta^3/2),  kt = 8 G* sqrt(R* delta),
///   Y* = E / (2 (1 - nu^2)),  G* = E / (4 (2 - nu)(1 + nu)),  R* = ri rj / (ri + rj),
/// and dashpots that give a restitution coefficient e (Tsuji et al. 1992):
///   gamma_n = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R* delta) m*),  beta = ln e / sqrt(ln^2 e + pi^2),
///   gamma_t = the same with 8 G* sqrt(R* delta) (hertz_tangential_damping; LIGGGHTS's default).
struct Material {
  ContactModel model = ContactModel::kLinear;
  double kn = 1.0;
  double kt = 1.0;  ///< default kt = kn, as the paper
  double mu = 0.5;  ///< friction coefficient
  double gn = 0.0;  ///< normal damping ratio
  double gt = 0.0;  ///< tangential damping ratio
  double density = 1.0;
  /// Local non-viscous damping (Cundall): each force component is reduced by
  /// alpha |f| in the direction of the particle's motion. 0 = off.
  double local_damping = 0.0;
  // Hertz-Mindlin's (model kHertz; kn, kt, gn and gt are then unused).
  double youngs_modulus = 0.0;  ///< E
  double poisson_ratio = 0.3;   ///< nu, in (-1, 0.5]
  double restitution = 1.0;     ///< e, in (0, 1]; 1 = no dashpots
  bool hertz_tangential_damping = true;

  bool has_dashpots() const {
    return model == ContactModel::kHertz ? restitution < 1 : gn > 0 || gt > 0;
  }
  /// What the scenes' stresses are given in units of: kn, or E for Hertz.
  double stress_unit() const { return model == ContactModel::kHertz ? youngs_modulus : kn; }
};

/// Hertz-Mindlin's constants of a pair of one material, computed once per force pass (the
/// logarithm stays out of the contact loop).
struct HertzConstants {
  double y_eff = 0;               ///< Y*
  double g_eff = 0;               ///< G*
  double normal_damping = 0;      ///< -2 sqrt(5/6) beta: gamma_n = this sqrt(Sn m*)
  double tangential_damping = 0;  ///< the same, or 0 without tangential dashpots
};

inline HertzConstants hertz_constants(const Material& m) {
  constexpr double kPi = 3.14159265358979323846;
  HertzConstants c;
  const double nu = m.poisson_ratio, e = m.youngs_modulus;
  c.y_eff = e / (2 * (1 - nu * nu));
  c.g_eff = e / (4 * (2 - nu) * (1 + nu));
  if (m.restitution < 1) {
    const double ln_e = std::log(m.restitution);
    const double beta = ln_e / std::sqrt(ln_e * ln_e + kPi * kPi);
    c.normal_damping = -2 * std::sqrt(5.0 / 6.0) * beta;
    c.tangential_damping = m.hertz_tangential_damping ? c.normal_damping : 0.0;
  }
  return c;
}

/// The critical time step: leapfrog is stable for dt < 2 / omega_max, and the highest
/// frequency of particles of mass m joined by springs k is at most 2 sqrt(k / m) (the
/// zone-boundary mode of a chain), so dt_crit = sqrt(m_min / k_max). A run's step is a
/// fraction of it.
inline double critical_time_step(double k_max, double m_min) {
  return std::sqrt(m_min / k_max);
}

/// Hertz's stiffness grows with the overlap, so it has no step of its own; its customary
/// scale (LIGGGHTS's check/timestep/gran) is the Rayleigh time of the smallest particle, the
/// time a surface wave takes to cross it: pi r sqrt(rho / G) / (0.1631 nu + 0.8766), with G
/// the shear modulus E / (2 (1 + nu)). Steps of 0.1-0.3 of it are usual.
inline double rayleigh_time_step(double radius, double density, double youngs_modulus,
                                 double poisson_ratio) {
  constexpr double kPi = 3.14159265358979323846;
  const double g = youngs_modulus / (2 * (1 + poisson_ratio));
  return kPi * radius * std::sqrt(density / g) / (0.1631 * poisson_ratio + 0.8766);
}

}  // namespace granpipe::sim::dem
