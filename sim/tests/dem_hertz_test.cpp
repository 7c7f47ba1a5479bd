// The Hertz-Mindlin model: the law against numbers derived by hand, and collisions against
// Hertz's solution. (Against LIGGGHTS itself: tests/hertz_liggghts_test.cpp.)
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "energy_record.hpp"
#include "granpipe_sim/dem/contact_law.hpp"
#include "granpipe_sim/dem/system.hpp"

using namespace granpipe::sim::dem;

namespace {
constexpr double kPi = 3.14159265358979323846;

/// E = 1e5, nu = 0.25: Y* = E / (2 (1 - nu^2)) = 1e5 / 1.875 = 53333.33...,
/// G* = E / (4 (2 - nu)(1 + nu)) = 1e5 / 8.75 = 11428.57...
Material hertz(double restitution = 1.0) {
  Material m;
  m.model = ContactModel::kHertz;
  m.youngs_modulus = 1e5;
  m.poisson_ratio = 0.25;
  m.restitution = restitution;
  m.mu = 0.5;
  return m;
}
constexpr double kYeff = 1e5 / 1.875, kGeff = 1e5 / 8.75;

}  // namespace

// Radii 0.5 and 0.3 (R* = 0.15 / 0.8 = 0.1875) pressed to an overlap of 0.01 at rest:
// Fn = 4/3 Y* sqrt(R*) delta^3/2; the reported stiffness is dFn/d(delta) (checked by a central
// difference) and the energy its integral 8/15 Y* sqrt(R*) delta^5/2.
TEST(HertzLaw, NormalForceStiffnessAndEnergyAreHertzs) {
  const Material m = hertz();
  auto force_at = [&](double delta) {
    Vec<3> xi = Vec<3>::Zero();
    ContactKinematics<3> k{{0.8 - delta, 0, 0}, 0.5, 0.3, Vec<3>::Zero(), 0.1};
    return contact_force(k, xi, 1e-3, m);
  };
  const double delta = 0.01, sqrt_r = std::sqrt(0.1875);
  const auto cf = force_at(delta);
  EXPECT_NEAR(cf.overlap, delta, 1e-15);
  EXPECT_NEAR(cf.on_j[0], 4.0 / 3.0 * kYeff * sqrt_r * std::pow(delta, 1.5), 1e-10);
  EXPECT_NEAR(cf.on_j[0], 30.792014, 1e-6);  // 71111.11 x 0.4330127 x 0.001
  const double h = 1e-6;
  EXPECT_NEAR(cf.stiffness, (force_at(delta + h).on_j[0] - force_at(delta - h).on_j[0]) / (2 * h),
              1e-6 * cf.stiffness);
  EXPECT_NEAR(cf.energy, 8.0 / 15.0 * kYeff * sqrt_r * std::pow(delta, 2.5), 1e-12);
  EXPECT_FALSE(cf.sliding);
}

// Mindlin's tangential stiffness: a small slide s at a fixed overlap gives
// Ft = 8 G* sqrt(R* delta) s, against the motion, until mu Fn; the same law in 2D.
TEST(HertzLaw, TangentialStiffnessIsMindlinsUpToTheFrictionLimit) {
  const Material m = hertz();
  const double delta = 0.01, kt = 8 * kGeff * std::sqrt(0.1875 * delta);
  const double fn = 4.0 / 3.0 * kYeff * std::sqrt(0.1875) * std::pow(delta, 1.5);
  Vec<3> xi = Vec<3>::Zero();
  ContactKinematics<3> k{{0.8 - delta, 0, 0}, 0.5, 0.3, {0, 1e-2, 0}, 0.1};
  const double dt = 1e-3;
  bool slid = false;
  for (int s = 1; s <= 1000; ++s) {  // mu Fn reached at step 389
    const auto cf = contact_force(k, xi, dt, m);
    const double elastic = kt * 1e-2 * dt * s;
    if (elastic < m.mu * fn * (1 - 1e-9)) {
      EXPECT_NEAR(cf.on_j[1], -elastic, 1e-9 * fn) << s;
    } else if (elastic > m.mu * fn * (1 + 1e-9)) {
      EXPECT_NEAR(cf.on_j[1], -m.mu * fn, 1e-9 * fn) << s;
      EXPECT_TRUE(cf.sliding);
      slid = true;
    }
  }
  EXPECT_TRUE(slid);
  Vec<2> xi2 = Vec<2>::Zero();
  ContactKinematics<2> k2{{0.8 - delta, 0}, 0.5, 0.3, {0, 1e-2}, 0.1};
  const auto cf2 = contact_force(k2, xi2, dt, m);
  EXPECT_NEAR(cf2.on_j[1], -kt * 1e-5, 1e-12);
  EXPECT_NEAR(cf2.on_j[0], fn, 1e-10);
}

// The dashpots of a restitution e: gamma_n = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R* delta) m*),
// beta = ln e / sqrt(ln^2 e + pi^2), worked here for e = 0.5 (beta = -0.21545...), and the
// tangential one with 8 G* sqrt(R* delta) in place of 2 Y* sqrt(R* delta), or none.
TEST(HertzLaw, DashpotsFollowTheRestitution) {
  Material m = hertz(0.5);
  const double delta = 0.01, meff = 0.1, vn = -0.2, vt = 0.003, root = std::sqrt(0.1875 * delta);
  const double beta = std::log(0.5) / std::sqrt(std::log(0.5) * std::log(0.5) + kPi * kPi);
  EXPECT_NEAR(beta, -0.2154537, 1e-7);
  const double gn = -2 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(2 * kYeff * root * meff);
  const double gt = -2 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(8 * kGeff * root * meff);
  const double dt = 1e-6;
  for (const bool tangential : {true, false}) {
    m.hertz_tangential_damping = tangential;
    Vec<3> xi = Vec<3>::Zero();
    // v_rel along the branch is separation; approaching at 0.2.
    ContactKinematics<3> k{{0.8 - delta, 0, 0}, 0.5, 0.3, {vn, vt, 0}, meff};
    const auto cf = contact_force(k, xi, dt, m);
    const double kn = 4.0 / 3.0 * kYeff * root, kt = 8 * kGeff * root;
    EXPECT_NEAR(cf.on_j[0], kn * delta - gn * vn, 1e-10);
    EXPECT_NEAR(cf.on_j[1], -kt * vt * dt - (tangential ? gt * vt : 0.0), 1e-12) << tangential;
  }
}

namespace {

/// Two spheres of radii r1, r2 meeting head-on at v0 (Hertz, no friction); returns (contact
/// duration, rebound speed / v0, the largest overlap).
std::tuple<double, double, double> hertz_collision(double r1, double r2, double v0, double e,
                                                   double youngs_modulus = 1e5) {
  Material m = hertz(e);
  m.mu = 0;
  m.youngs_modulus = youngs_modulus;
  const double y_eff = kYeff * youngs_modulus / 1e5;
  System<3> s(Mat<3>::Identity() * 100 * (r1 + r2), Vec<3>::Zero(), m, 0.1 * std::min(r1, r2));
  Vec<3> a = Vec<3>::Constant(50 * (r1 + r2)), b = a;
  b[0] += r1 + r2 + 1e-4 * std::min(r1, r2);
  s.add(1, a, r1);
  s.add(2, b, r2);
  s.u[0][0] = v0 * s.m[1] / (s.m[0] + s.m[1]);
  s.u[1][0] = -v0 * s.m[0] / (s.m[0] + s.m[1]);
  s.compute_forces();
  // The step: a thousandth of the undamped duration.
  const double meff = s.m[0] * s.m[1] / (s.m[0] + s.m[1]), reff = r1 * r2 / (r1 + r2);
  const double dm = std::pow(15 * meff * v0 * v0 / (16 * y_eff * std::sqrt(reff)), 0.4);
  const double dt = 3e-3 * dm / v0;
  double t_in = -1, t_out = -1, worst = 0;
  for (int k = 0; k < 100000 && t_out < 0; ++k) {
    s.step(dt);
    const bool touching = s.contacts() > 0;
    if (touching && t_in < 0) t_in = s.time;
    if (touching) worst = std::max(worst, r1 + r2 - (s.x[1] - s.x[0]).norm());
    if (!touching && t_in >= 0) t_out = s.time;
  }
  return {t_out - t_in, (s.u[1][0] - s.u[0][0]) / v0, worst};
}

}  // namespace

// Hertz's elastic collision: m* d'' = -4/3 Y* sqrt(R*) d^3/2 gives the largest overlap
// d_m = (15 m* v0^2 / (16 Y* sqrt(R*)))^2/5 and the duration 2 (d_m / v0) I, where
// I = the integral of (1 - x^5/2)^-1/2 over [0, 1] = (2/5) B(2/5, 1/2) = 1.4716...; so the
// duration scales as v0^-1/5. Equal sizes and a size ratio of 4, at v0 1e-3 and 1.
TEST(HertzCollision, ElasticCollisionIsHertzs) {
  const double integral = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  EXPECT_NEAR(integral, 1.4716, 1e-4);
  for (const double ratio : {1.0, 4.0})
    for (const double v0 : {1e-3, 1.0}) {
      const double r1 = 0.5, r2 = 0.5 * ratio;
      const double m1 = 4.0 / 3 * kPi * std::pow(r1, 3), m2 = 4.0 / 3 * kPi * std::pow(r2, 3);
      const double meff = m1 * m2 / (m1 + m2), reff = r1 * r2 / (r1 + r2);
      const double dm = std::pow(15 * meff * v0 * v0 / (16 * kYeff * std::sqrt(reff)), 0.4);
      const auto [duration, e, worst] = hertz_collision(r1, r2, v0, 1.0);
      EXPECT_NEAR(worst, dm, 1e-3 * dm) << ratio << " " << v0;
      EXPECT_NEAR(duration, 2 * dm / v0 * integral, 5e-3 * duration) << ratio << " " << v0;
      EXPECT_NEAR(e, 1.0, 1e-4) << ratio << " " << v0;
    }
}

// The same with a modulus 1e3 times softer and 1e7 times stiffer, at 0.01 (largest overlaps of
// 8e-3 and 8e-7 of the radius): the time step follows, and the solution still holds.
TEST(HertzCollision, VerySoftAndVeryStiffSpheresCollideAsHertzsSolution) {
  const double integral = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  for (const double youngs : {1e2, 1e12}) {
    const double r = 0.5, m1 = 4.0 / 3 * kPi * std::pow(r, 3), meff = m1 / 2, v0 = 0.01;
    const double y_eff = kYeff * youngs / 1e5;
    const double dm = std::pow(15 * meff * v0 * v0 / (16 * y_eff * std::sqrt(r / 2)), 0.4);
    const auto [duration, e, worst] = hertz_collision(r, r, v0, 1.0, youngs);
    EXPECT_NEAR(worst, dm, 1e-3 * dm) << youngs;
    EXPECT_NEAR(duration, 2 * dm / v0 * integral, 5e-3 * duration) << youngs;
    EXPECT_NEAR(e, 1.0, 1e-4) << youngs;
    // And damped: the restitution of every modulus is the same number.
    EXPECT_NEAR(std::get<1>(hertz_collision(r, r, v0, 0.5, youngs)),
                std::get<1>(hertz_collision(r, r, v0, 0.5)), 1e-3)
        << youngs;
  }
}

// With damping ~ delta^1/4 the equation of the overlap scales: the restitution is the same
// at every impact speed (Tsuji et al. 1992), the property the model is chosen for, and it
// falls with e's input in order. It is the input only roughly (0.90, 0.55 and 0.25 for 0.9,
// 0.5 and 0.1): the sqrt(5/6) beta of LIGGGHTS is a fit, and the normal force that may not
// pull lets go early. tests/hertz_liggghts_test.cpp has LIGGGHTS give the same numbers.
TEST(HertzCollision, RestitutionDoesNotDependOnTheImpactSpeed) {
  double previous = 1.0;
  for (const double e : {0.9, 0.5, 0.1}) {
    const double slow = std::get<1>(hertz_collision(0.5, 0.5, 1e-3, e));
    const double fast = std::get<1>(hertz_collision(0.5, 0.5, 1.0, e));
    EXPECT_NEAR(slow, fast, 1e-3) << e;
    EXPECT_NEAR(slow, e, 0.16) << e;
    EXPECT_LT(slow, previous);
    previous = slow;
  }
}

// Without damping or friction, a dense gas of Hertz spheres keeps its energy (bounded
// leapfrog error, no drift): the energy reported is the one the forces derive from.
TEST(HertzCollision, EnergyIsConservedWithoutDampingOrFriction) {
  Material m = hertz();
  m.mu = 0;
  System<3> s(Mat<3>::Identity() * 10, Vec<3>::Zero(), m, 0.2);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int id = 0;
  for (int a = 0; a < 5; ++a)
    for (int b = 0; b < 5; ++b)
      for (int c = 0; c < 5; ++c) {
        const auto k =
            s.add(++id, Vec<3>(2.0 * a + 1, 2.0 * b + 1, 2.0 * c + 1), 0.9 + 0.05 * (u(rng) + 1));
        s.u[k] = Vec<3>(u(rng), u(rng), u(rng));
      }
  const test::EnergyRecord e = test::energy_record(s, 0.02 * s.critical_time_step(), 20000);
  EXPECT_GT(e.most_elastic, 0.01) << "the springs held a share of the energy";
  EXPECT_EQ(s.counters().dangerous_builds, 0);
  EXPECT_LT(e.worst, 1e-3);
  EXPECT_LT(e.drift, 1e-3) << "no drift";
}

// The time scale: the smallest particle's Rayleigh time pi r sqrt(rho / G) / (0.1631 nu +
// 0.8766), G = E / (2 (1 + nu)): for r = 0.25, rho = 2, E = 1e5, nu = 0.25 (G = 4e4)
// 0.25 pi sqrt(5e-5) / 0.917375 = 0.0060538...
TEST(HertzCollision, TheTimeScaleIsTheSmallestParticlesRayleighTime) {
  Material m = hertz();
  m.density = 2;
  System<3> s(Mat<3>::Identity() * 10, Vec<3>::Zero(), m, 0.2);
  s.add(1, Vec<3>(1, 1, 1), 0.5);
  s.add(2, Vec<3>(5, 5, 5), 0.25);
  EXPECT_NEAR(s.critical_time_step(), 0.25 * kPi * std::sqrt(5e-5) / 0.917375, 1e-12);
  EXPECT_NEAR(s.critical_time_step(), 0.0060538, 1e-7);
}
