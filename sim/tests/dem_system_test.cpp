// The DEM system: exact cases and extremes.
#include <gtest/gtest.h>

#include <unistd.h>
#include <fstream>

#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <tuple>

#include "energy_record.hpp"
#include "granpipe/error.hpp"
#include "granpipe_sim/dem/fire.hpp"
#include "granpipe_sim/dem/system.hpp"

using namespace granpipe::sim::dem;

namespace {
constexpr double kPi = 3.14159265358979323846;

template <int D>
Mat<D> cube(double L) {
  return Mat<D>::Identity() * L;
}

/// n x n disks of radius 0.52 +- 0.05 on a jittered square lattice of spacing 1 (so they
/// overlap), frictional and damped, under simple shear L_xy = 1e-3: a dense packing whose
/// contacts slide and rebuild.
System<2> sheared_square_packing(int n, std::uint64_t seed) {
  Material m;
  m.kn = 1e4;
  m.kt = 1e4;
  m.mu = 0.5;
  m.local_damping = 0.7;
  System<2> s(cube<2>(n), Vec<2>::Zero(), m, 0.1);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  int id = 0;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      s.add(++id, Vec<2>(a + 0.5 + u(rng), b + 0.5 + u(rng)), 0.52 + u(rng));
  s.L(0, 1) = 1e-3;
  return s;
}

/// s's complete state in `file`, and a fresh system loaded from it.
void save_state_to(const System<2>& s, const std::filesystem::path& file) {
  ArchiveWriter w(file);
  s.save_state(w);
  w.close();
}
System<2> loaded_from(const std::filesystem::path& file) {
  System<2> t(cube<2>(1), Vec<2>::Zero(), Material{}, 1.0);
  ArchiveReader r(file);
  t.load_state(r);
  r.finish();
  return t;
}

/// Two particles approaching head-on along x at relative speed v0; returns (contact
/// duration, rebound speed / v0).
template <int D>
std::pair<double, double> collide(double r1, double r2, double zeta, double frac = 0.01,
                                  double kn = 1e4) {
  Material m;
  m.kn = kn;
  m.kt = kn;
  m.mu = 0.0;
  m.gn = zeta;
  System<D> s(cube<D>(100 * (r1 + r2)), Vec<D>::Zero(), m, 0.1 * std::min(r1, r2));
  Vec<D> a = Vec<D>::Constant(50 * (r1 + r2)), b = a;
  b[0] += r1 + r2 + 1e-3 * std::min(r1, r2);
  s.add(1, a, r1);
  s.add(2, b, r2);
  const double v0 = 0.01;
  s.u[0][0] = v0 * s.m[1] / (s.m[0] + s.m[1]);
  s.u[1][0] = -v0 * s.m[0] / (s.m[0] + s.m[1]);
  const double dt = frac * s.critical_time_step();
  s.compute_forces();
  double t_in = -1, t_out = -1;
  for (int k = 0; k < 10000000 && t_out < 0; ++k) {
    s.step(dt);
    const bool touching = s.contacts() > 0;
    if (touching && t_in < 0) t_in = s.time;
    if (!touching && t_in >= 0) t_out = s.time;
  }
  return {t_out - t_in, (s.u[1][0] - s.u[0][0]) / v0};  // separation speed over approach
}

/// The spring-dashpot solution (derived below): (contact duration, restitution) of a pair of
/// reduced mass meff meeting at v0 on a spring kn with damping ratio zeta.
std::pair<double, double> analytic_collision(double kn, double zeta, double meff, double v0) {
  const double w0 = std::sqrt(kn / meff), a = zeta * w0, w = w0 * std::sqrt(1 - zeta * zeta);
  const double ts = (kPi - std::atan2(2 * a * w, w0 * w0 - 2 * a * a)) / w;
  const double delta = v0 / w * std::exp(-a * ts) * std::sin(w * ts);
  const double rate = v0 / w * std::exp(-a * ts) * (w * std::cos(w * ts) - a * std::sin(w * ts));
  return {ts + delta / -rate, -rate / v0};
}

}  // namespace

// The binary collision against the spring-dashpot solution. The overlap obeys
// m delta'' = -kn delta - c delta' (c = 2 zeta sqrt(kn m), m the reduced mass), so
// delta = (v0 / w) exp(-a t) sin(w t) with a = zeta w0, w = w0 sqrt(1 - zeta^2). The law's
// normal force kn delta + c delta' never pulls: it reaches zero while the pair still overlaps,
// at tan(w t*) = -2 a w / (w0^2 - 2 a^2), and from then on the pair separates freely at
// -delta'(t*). So restitution e = -delta'(t*) / v0 and the overlap lasts
// t* + delta(t*) / -delta'(t*). (Undamped: t* = pi / w0, e = 1.) Checked in 2D and 3D, for
// equal sizes and a size ratio of 10.
TEST(DemSystem, BinaryCollisionMatchesTheSpringDashpotSolution) {
  for (double zeta : {0.0, 0.1, 0.5}) {
    for (double ratio : {1.0, 10.0}) {
      const double r1 = 0.5, r2 = 0.5 * ratio;
      auto check = [&](auto dim, double m1, double m2) {
        constexpr int D = decltype(dim)::value;
        const auto [duration, e] = collide<D>(r1, r2, zeta);
        const auto [expect_t, expect_e] = analytic_collision(1e4, zeta, m1 * m2 / (m1 + m2), 0.01);
        EXPECT_NEAR(duration, expect_t, 0.01 * expect_t)
            << D << "D zeta " << zeta << " ratio " << ratio;
        EXPECT_NEAR(e, expect_e, 0.005) << D << "D zeta " << zeta << " ratio " << ratio;
      };
      check(std::integral_constant<int, 2>{}, kPi * r1 * r1, kPi * r2 * r2);
      check(std::integral_constant<int, 3>{}, 4.0 / 3 * kPi * std::pow(r1, 3),
            4.0 / 3 * kPi * std::pow(r2, 3));
    }
  }
}

// The same collision with springs 1e6 times softer and 1e6 times stiffer: the time step
// follows the critical step, the duration scales as 1/sqrt(kn) and the restitution is the
// same (an overlap of 1e-7 of the radius in the stiff case, of 0.1 in the soft one).
TEST(DemSystem, VerySoftAndVeryStiffSpringsCollideAsTheAnalyticSolution) {
  for (const double kn : {1e-2, 1e10}) {
    const double zeta = 0.1, r = 0.5;
    const auto [duration, e] = collide<2>(r, r, zeta, 0.01, kn);
    const auto [expect_t, expect_e] = analytic_collision(kn, zeta, kPi * r * r / 2, 0.01);
    EXPECT_NEAR(duration, expect_t, 0.01 * expect_t) << kn;
    EXPECT_NEAR(e, expect_e, 0.005) << kn;
  }
}

// Without damping or friction, a dense periodic gas conserves energy: the leapfrog's error
// stays bounded (no drift) over a long run.
TEST(DemSystem, EnergyIsConservedWithoutDampingOrFriction) {
  Material m;
  m.kn = 1e3;
  m.mu = 0;
  System<2> s(cube<2>(20), Vec<2>::Zero(), m, 0.2);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  int id = 0;
  for (int a = 0; a < 10; ++a)
    for (int b = 0; b < 10; ++b) {
      const auto k = s.add(++id, Vec<2>(2.0 * a + 1, 2.0 * b + 1), 0.9 + 0.1 * (u(rng) + 1) / 2);
      s.u[k] = Vec<2>(u(rng), u(rng));
    }
  const test::EnergyRecord e = test::energy_record(s, 0.02 * s.critical_time_step(), 40000);
  EXPECT_GT(s.counters().builds, 10);
  EXPECT_EQ(s.counters().dangerous_builds, 0);
  EXPECT_LT(e.worst, 1e-3) << "bounded: O(dt^2), 1.7e-4 here";
  EXPECT_LT(e.drift, 1e-3) << "no drift";
}

// A contact-free gas at rest in the cell's field deforms affinely and exactly: every
// particle keeps its fractional position; total velocity L x.
TEST(DemSystem, ContactFreeGasDeformsAffinely) {
  Material m;
  Mat<3> h;
  h << 10, 2, 0, 0, 10, 1, 0, 0, 10;
  System<3> s(h, Vec<3>(1, 2, 3), m, 0.1);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec<3>> s0;
  for (int k = 0; k < 20; ++k) {
    Vec<3> f(u(rng), u(rng), u(rng));
    s0.push_back(f);
    s.add(k, s.origin + h * f, 0.05);
  }
  s.L << -0.01, 0.02, 0, 0, 0.005, 0, 0, 0, 0;
  for (int k = 0; k < 1000; ++k) s.step(0.01);
  for (std::size_t k = 0; k < s0.size(); ++k)
    EXPECT_LT((s.h.inverse() * (s.x[k] - s.origin) - s0[k]).norm(), 1e-12);
  EXPECT_EQ(s.contacts(), 0u);
}

TEST(DemSystem, CriticalTimeStepIsAStabilityLimit) {
  // A periodic chain of disks, each overlapping both neighbours by 0.02 and nudged by 1e-4, so
  // that no contact ever opens: a linear chain, whose highest frequency is 2 sqrt(kn / m).
  // Leapfrog is stable below dt = sqrt(m / kn), the critical step, and unstable above it.
  auto growth = [](double frac) {
    Material m;
    m.kn = 1e3;
    m.kt = 0;
    m.mu = 0;
    const int n = 20;
    Mat<2> h = Mat<2>::Identity() * 20;
    h(0, 0) = 0.98 * n;
    System<2> s(h, Vec<2>::Zero(), m, 0.1);
    for (int k = 0; k < n; ++k) s.add(k, Vec<2>(0.98 * k + 0.5 + (k % 2 ? 1e-4 : -1e-4), 5), 0.5);
    const double dt = frac * s.critical_time_step();
    s.compute_forces();
    const double e0 = s.elastic_energy();
    double emax = 0;
    for (int k = 0; k < 5000; ++k) {
      s.step(dt);
      emax = std::max(emax, s.elastic_energy());
      if (s.contacts() != static_cast<std::size_t>(n)) return 1e300;  // a contact opened
    }
    return emax / e0;
  };
  EXPECT_LT(growth(0.95), 1.1);
  EXPECT_GT(growth(1.05), 1e3);
}

// Density scaling: the light particles take the floor's mass, their moments of inertia grow by
// the same factor (a disk stays a disk: I = m r^2 / 2), the heavy ones are untouched, and the
// critical step is the floor's. The kick uses the raised mass: one step from rest moves each
// particle's velocity by f dt / m.
TEST(DemSystem, RaisingTheLightMassesKeepsTheirShapeAndLengthensTheCriticalStep) {
  Material mat;
  mat.kn = mat.kt = 1e4;
  mat.mu = 0.5;
  System<2> s(cube<2>(10), Vec<2>::Zero(), mat, 0.1);
  const double radii[] = {0.25, 0.5, 1.0};
  for (int k = 0; k < 3; ++k) s.add(k + 1, Vec<2>(2.0 + 1.5 * k - 0.1 * (k == 2), 5), radii[k]);
  const double heavy_m = s.m[2], heavy_i = s.inertia[2];
  const double before = s.critical_time_step();
  EXPECT_DOUBLE_EQ(before, std::sqrt(kPi * 0.25 * 0.25 / (3 * mat.kt)));  // kt (1 + m r^2 / I)
  EXPECT_EQ(s.raise_masses_to(1.0), 2u);
  EXPECT_EQ(s.m[0], 1.0);
  EXPECT_EQ(s.m[1], 1.0);
  EXPECT_EQ(s.m[2], heavy_m);
  EXPECT_EQ(s.inertia[2], heavy_i);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(s.inertia[k] / (s.m[k] * radii[k] * radii[k]), 0.5, 1e-15) << k;
  EXPECT_DOUBLE_EQ(s.critical_time_step(), std::sqrt(1.0 / (3 * mat.kt)));
  EXPECT_EQ(s.raise_masses_to(0.5), 0u);  // nothing lighter any more

  s.compute_forces();
  ASSERT_EQ(s.contacts(), 1u);  // the two larger disks overlap by 0.1
  const Vec<2> f1 = s.f[1], f2 = s.f[2];
  const double dt = 1e-3;
  s.step(dt);
  EXPECT_NEAR(s.u[1].x(), f1.x() * dt / 1.0, 1e-15);
  EXPECT_NEAR(s.u[2].x(), f2.x() * dt / heavy_m, 1e-15);
}

// A cell holding only two particles, narrower than three cutoffs: pairs through every image,
// including a particle touching its own image (counted once, pushing it both ways).
TEST(DemSystem, TinyCellsFindContactsThroughEveryImage) {
  Material m;
  m.kn = 100;
  System<2> s(cube<2>(1.9), Vec<2>::Zero(), m, 0.05);
  s.add(1, Vec<2>(0.5, 0.5), 1.0);  // overlaps its own images: 1.9 < 2
  s.compute_forces();
  // Images at +x and +y (and -x, -y seen from the other side): 2 pairs, equal and opposite.
  EXPECT_EQ(s.contacts(), 2u);
  EXPECT_LT(s.f[0].norm(), 1e-12);
  const Mat<2> sigma = s.stress();
  EXPECT_NEAR(sigma(0, 0), 100 * 0.1 * 1.9 / (1.9 * 1.9), 1e-12);  // kn delta l / V
  EXPECT_NEAR(sigma(1, 1), sigma(0, 0), 1e-12);
  EXPECT_NEAR(sigma(0, 1), 0, 1e-12);
}

TEST(DemSystem, RefusesImpossibleInput) {
  Material m;
  EXPECT_THROW(System<2>(Mat<2>::Zero(), Vec<2>::Zero(), m, 0.1), granpipe::InputError);
  EXPECT_THROW(System<2>(cube<2>(1), Vec<2>::Zero(), m, 0.0), granpipe::InputError);
  System<2> s(cube<2>(1), Vec<2>::Zero(), m, 0.1);
  EXPECT_THROW(s.add(1, Vec<2>::Zero(), 0.0), granpipe::InputError);
  // Hertz's constants out of range (E = 0 is the default: a material made for the linear
  // model and switched to Hertz without a modulus).
  m.model = ContactModel::kHertz;
  EXPECT_THROW(System<3>(cube<3>(1), Vec<3>::Zero(), m, 0.1), granpipe::InputError);
  m.youngs_modulus = 1e5;
  EXPECT_NO_THROW(System<3>(cube<3>(1), Vec<3>::Zero(), m, 0.1));
  for (const double nu : {-1.0, 0.6, std::nan("")}) {
    Material bad = m;
    bad.poisson_ratio = nu;
    EXPECT_THROW(System<3>(cube<3>(1), Vec<3>::Zero(), bad, 0.1), granpipe::InputError) << nu;
  }
  for (const double e : {0.0, 1.5, std::nan("")}) {
    Material bad = m;
    bad.restitution = e;
    EXPECT_THROW(System<3>(cube<3>(1), Vec<3>::Zero(), bad, 0.1), granpipe::InputError) << e;
  }
}

// Threads split the pair loop and add the parts in thread order: two runs with the same
// count are identical bit for bit, and a different count differs only by rounding (here,
// over a short run of a dense sheared packing before chaos amplifies it).
// In insertion order (rows of the lattice) and in space order (as simulate runs), where each
// thread's pairs hand the particles of the next thread's range over a list.
TEST(DemSystem, ThreadsAreReproducibleAndAgreeToRounding) {
  for (const bool sorted : {false, true}) {
    auto run = [sorted](int threads) {
      System<2> s = sheared_square_packing(24, 5);
      s.set_threads(threads);
      s.set_spatial_order(sorted);
      const double dt = 0.2 * s.critical_time_step();
      s.compute_forces();
      for (int k = 0; k < 300; ++k) s.step(dt);
      return s;
    };
    const System<2> a = run(2), b = run(2), c = run(1), d = run(3);
    EXPECT_EQ(a.threads(), 2);
    ASSERT_GT(a.contacts(), 500u);
    ASSERT_EQ(a.id, c.id);  // the same order: it depends on the positions alone
    double worst = 0;
    for (std::size_t k = 0; k < a.x.size(); ++k) {
      ASSERT_EQ(a.x[k], b.x[k]) << k;  // bitwise
      ASSERT_EQ(a.u[k], b.u[k]) << k;
      worst = std::max(worst, (a.x[k] - c.x[k]).norm());
      worst = std::max(worst, (d.x[k] - c.x[k]).norm());
    }
    EXPECT_LT(worst, 1e-9) << sorted;
    EXPECT_TRUE(a.stress().isApprox(c.stress(), 1e-9)) << sorted;
    EXPECT_NEAR(a.unbalanced_force_ratio(), c.unbalanced_force_ratio(),
                1e-9 * c.unbalanced_force_ratio());
  }
  EXPECT_THROW(sheared_square_packing(4, 1).set_threads(0), granpipe::InputError);
}

// Local damping, by hand: each force component is reduced by alpha |f| against the
// component's motion. Two frictionless head-on contacts along x: in one the disks approach
// (the contact force opposes the motion, so it acts as (1 + alpha) f), in the other they
// separate (with the motion: (1 - alpha) f); y moves with no force and keeps its speed.
TEST(DemSystem, LocalDampingActsAgainstEachComponentsMotion) {
  Material m;
  m.kn = 1e4;
  m.mu = 0.0;
  m.local_damping = 0.3;
  System<2> s(cube<2>(20), Vec<2>::Zero(), m, 0.1);
  s.add(1, Vec<2>(5, 5), 0.5);
  s.add(2, Vec<2>(5.9, 5), 0.5);
  s.add(3, Vec<2>(12, 12), 0.5);
  s.add(4, Vec<2>(12.9, 12), 0.5);
  s.u[0] = Vec<2>(0.1, 0.05);  // approaching, and drifting along y
  s.u[1] = Vec<2>(-0.1, -0.05);
  s.u[2] = Vec<2>(-0.1, 0);  // separating
  s.u[3] = Vec<2>(0.1, 0);
  s.compute_forces();
  const auto f = s.f;
  const auto u = s.u;
  const auto x = s.x;
  ASSERT_LT(f[0][0], 0);
  ASSERT_EQ(f[0][1], 0);
  const double dt = 0.1 * s.critical_time_step();
  s.step(dt);
  for (int p : {0, 1}) {
    EXPECT_NEAR(s.u[p][0], u[p][0] + 1.3 * f[p][0] * dt / s.m[p], 1e-14) << p;
    EXPECT_EQ(s.u[p][1], u[p][1]) << p;
  }
  for (int p : {2, 3}) {
    EXPECT_NEAR(s.u[p][0], u[p][0] + 0.7 * f[p][0] * dt / s.m[p], 1e-14) << p;
    EXPECT_EQ(s.u[p][1], 0.0) << p;
  }
  for (int p = 0; p < 4; ++p) {
    EXPECT_NEAR((s.x[p] - x[p] - s.u[p] * dt).norm(), 0, 1e-15) << p;
    EXPECT_EQ(s.w[p][0], 0.0);
  }
}

// Particles re-sorted in space carry their contacts along: the sheared packing, sorted after
// 150 steps (its pairs then have tangential histories), steps as the unsorted one does, to
// rounding. A pair whose ends swapped order is turned round, its history with it: by the
// particles' ids, each history equals the unsorted run's, or its negative where the pair
// is listed the other way round.
TEST(DemSystem, SpatialOrderCarriesEveryParticleAndContactHistory) {
  auto run = [](bool sort_midway, int steps) {
    System<2> s = sheared_square_packing(24, 5);
    const double dt = 0.2 * s.critical_time_step();
    s.compute_forces();
    for (int k = 0; k < 150; ++k) s.step(dt);
    s.set_spatial_order(sort_midway);
    for (int k = 0; k < steps; ++k) s.step(dt);
    return s;
  };
  for (int steps : {1, 150}) {
    const System<2> a = run(true, steps), b = run(false, steps);
    ASSERT_EQ(a.x.size(), b.x.size());
    std::vector<std::size_t> row(a.x.size());  // b's index (= id - 1) -> a's
    std::size_t moved = 0;
    for (std::size_t k = 0; k < a.x.size(); ++k) {
      row[static_cast<std::size_t>(a.id[k] - 1)] = k;
      moved += a.id[k] != b.id[k];
    }
    EXPECT_GT(moved, a.x.size() / 2) << "the order changed";
    double worst = 0;
    for (std::size_t k = 0; k < b.x.size(); ++k) {
      EXPECT_EQ(a.r[row[k]], b.r[k]);
      worst = std::max(worst, (a.x[row[k]] - b.x[k]).norm());
    }
    EXPECT_LT(worst, 1e-9) << steps;
    EXPECT_TRUE(a.stress().isApprox(b.stress(), 1e-9)) << steps;
    EXPECT_EQ(a.contacts(), b.contacts()) << steps;
    // Histories, pair by pair.
    std::map<std::tuple<std::int64_t, std::int64_t, int, int>, Vec<2>> hist;
    for (const auto& p : b.pairs()) hist[{b.id[p.i], b.id[p.j], p.n[0], p.n[1]}] = p.xi;
    std::size_t turned = 0, sliding = 0;
    double largest = 0, off = 0;
    for (const auto& p : a.pairs()) {
      const std::int64_t ii = a.id[p.i], jj = a.id[p.j];
      const bool turn = ii > jj;
      const auto it =
          turn ? hist.find({jj, ii, -p.n[0], -p.n[1]}) : hist.find({ii, jj, p.n[0], p.n[1]});
      ASSERT_NE(it, hist.end()) << ii << " " << jj;
      const Vec<2> expect = turn ? Vec<2>(-it->second) : it->second;
      turned += turn && it->second.norm() > 0;
      sliding += p.xi.norm() > 0;
      largest = std::max(largest, expect.norm());
      off = std::max(off, (p.xi - expect).norm());
    }
    EXPECT_GT(turned, 20u) << "pairs with a history were turned round";
    EXPECT_GT(sliding, 300u);
    EXPECT_LT(off, 1e-6 * largest) << steps;
  }
}

// The extremes of the spatial order: no particle, and one particle touching its own images
// in a cell narrower than three cutoffs (the pairs through every image), sorted and stepped.
TEST(DemSystem, SpatialOrderOfAnEmptyAndAOneParticleCell) {
  Material m;
  m.kn = 1e4;
  m.mu = 0.5;
  System<2> empty(cube<2>(5), Vec<2>::Zero(), m, 0.1);
  empty.set_spatial_order(true);
  empty.compute_forces();
  empty.step(1e-3);
  EXPECT_EQ(empty.contacts(), 0u);
  Mat<2> h;
  h << 0.95, 0, 0, 3;
  System<2> one(h, Vec<2>::Zero(), m, 0.05);
  one.set_spatial_order(true);
  one.add(7, Vec<2>(0.5, 1.5), 0.5);
  one.L(0, 1) = 1e-3;
  one.compute_forces();
  ASSERT_EQ(one.contacts(), 1u);  // with its image at +x (and the same pair once)
  for (int k = 0; k < 100; ++k) one.step(0.05 * one.critical_time_step());
  EXPECT_EQ(one.id[0], 7);
  EXPECT_NEAR(one.f[0].norm(), 0, 1e-9);  // its two contacts with its images cancel
  EXPECT_TRUE(one.x[0].allFinite());
}

// The rebuild check (done during the drift, by every thread over its particles) neither
// misses a contact nor lags: with a skin of 0.005 the sheared packing rebuilds often, no
// build is dangerous (a touching pair the previous list lacked), and 1 and 2 threads rebuild
// at the same steps.
TEST(DemSystem, FrequentRebuildsMissNoContact) {
  auto run = [](int threads) {
    System<2> s = sheared_square_packing(24, 8);
    s.set_threads(threads);
    const double dt = 0.2 * s.critical_time_step();
    s.compute_forces();
    for (int k = 0; k < 300; ++k) s.step(dt);  // the lattice's overlaps relax first
    const auto before = s.counters().dangerous_builds;
    s.skin = 0.005;
    s.L(0, 1) = 1e-2;
    std::vector<std::int64_t> builds;
    for (int k = 0; k < 400; ++k) {
      s.step(dt);
      builds.push_back(s.counters().builds);
    }
    EXPECT_EQ(s.counters().dangerous_builds, before) << threads;
    return builds;
  };
  const auto one = run(1), two = run(2);
  EXPECT_GT(one.back(), 20);
  EXPECT_EQ(one, two);
}

// The unbalanced-force ratio gathered with the forces (as a compaction asks for it) is the
// ratio taken in a pass of its own, bit for bit, on 1 and 2 threads, and tracking it changes
// nothing else.
TEST(DemSystem, TrackedUnbalanceIsTheUntrackedOneBitForBit) {
  for (int threads : {1, 2}) {
    System<2> a = sheared_square_packing(24, 9), b = sheared_square_packing(24, 9);
    a.set_threads(threads);
    b.set_threads(threads);
    a.set_track_unbalance(true);
    const double dt = 0.2 * a.critical_time_step();
    a.compute_forces();
    b.compute_forces();
    for (int k = 0; k < 200; ++k) {
      a.step(dt);
      b.step(dt);
      if (k % 20 == 0) {
        ASSERT_EQ(a.unbalanced_force_ratio(), b.unbalanced_force_ratio()) << threads << " " << k;
        ASSERT_GT(a.unbalanced_force_ratio(), 0);
      }
    }
    for (std::size_t p = 0; p < a.x.size(); ++p) ASSERT_EQ(a.x[p], b.x[p]) << threads;
  }
}

// FIRE's mixing done in the step's own pass, its sums from the force pass, is the serial
// mixing it replaced (sums in particle order, velocities mixed, then a plain step) bit for bit
// on one thread; on two, the tracked sums are the untracked ones bit for bit. A sheared
// frictional packing, 300 steps, with FIRE's stops among them (the mixing's both branches).
TEST(DemSystem, FireMixedInTheStepIsTheSerialMixBitForBit) {
  auto undamped = [] {
    System<2> s = sheared_square_packing(20, 3);
    s.material.local_damping = 0;
    return s;
  };
  System<2> fused = undamped(), serial = undamped();
  fused.set_track_power(true);
  const double dt_max = 0.5 * fused.critical_time_step();
  FireState fire_fused, fire_serial;
  int stops = 0;
  fused.compute_forces();
  serial.compute_forces();
  for (int k = 0; k < 300; ++k) {
    const FireStep next = fire_step(fused, fire_fused, dt_max);
    stops += next.mix.kind == VelocityMix::Kind::kStop;
    fused.step(next.dt, next.mix);
    // The reference: FIRE as it was, a pass of its own before a plain step.
    if (!(fire_serial.dt > 0)) fire_serial = {dt_max / 10, 0.1, 0};
    double power = 0, vv = 0, ff = 0;
    for (std::size_t p = 0; p < serial.x.size(); ++p) {
      power += serial.f[p].dot(serial.u[p]) + serial.torque[p].dot(serial.w[p]);
      vv += serial.u[p].squaredNorm();
      ff += serial.f[p].squaredNorm();
    }
    if (power > 0) {
      const double scale = ff > 0 ? fire_serial.alpha * std::sqrt(vv / ff) : 0.0;
      for (std::size_t p = 0; p < serial.x.size(); ++p)
        serial.u[p] = (1 - fire_serial.alpha) * serial.u[p] + scale * serial.f[p];
      if (++fire_serial.positive > 5) {
        fire_serial.dt = std::min(fire_serial.dt * 1.1, dt_max);
        fire_serial.alpha *= 0.99;
      }
    } else {
      fire_serial.positive = 0;
      fire_serial.dt *= 0.5;
      fire_serial.alpha = 0.1;
      for (auto& u : serial.u) u.setZero();
      for (auto& w : serial.w) w.setZero();
    }
    ASSERT_EQ(next.dt, fire_serial.dt) << k;
    serial.step(fire_serial.dt);
  }
  EXPECT_GT(stops, 0);
  for (std::size_t p = 0; p < fused.x.size(); ++p) {
    ASSERT_EQ(fused.x[p], serial.x[p]) << p;
    ASSERT_EQ(fused.u[p], serial.u[p]) << p;
  }
  System<2> a = undamped(), b = undamped();
  a.set_threads(2);
  b.set_threads(2);
  a.set_track_power(true);
  a.compute_forces();
  b.compute_forces();
  FireState fa, fb;
  for (int k = 0; k < 100; ++k) {
    const PowerSums pa = a.power_sums(), pb = b.power_sums();
    ASSERT_EQ(pa.power, pb.power) << k;
    ASSERT_EQ(pa.vv, pb.vv) << k;
    ASSERT_EQ(pa.ff, pb.ff) << k;
    const FireStep na = fire_step(a, fa, dt_max), nb = fire_step(b, fb, dt_max);
    a.step(na.dt, na.mix);
    b.step(nb.dt, nb.mix);
  }
}

// Each particle's accumulated rotation is the sum of its spin times the step, exactly, through
// steps of varying length, a re-sort in space and a saved and loaded state.
TEST(DemSystem, TheAccumulatedRotationIsTheSumOfSpinTimesStep) {
  Material m;
  m.kn = 1e4;
  m.local_damping = 0.7;  // acts on torques only: a free spin keeps its rate
  System<2> s(cube<2>(20), Vec<2>::Zero(), m, 0.1);
  std::map<std::int64_t, double> spin, want;
  for (int k = 0; k < 30; ++k) {
    s.add(100 - k, Vec<2>(1.0 + (k % 6) * 3.1, 1.0 + (k / 6) * 3.3), 0.5);
    s.w.back()[0] = spin[100 - k] = 0.1 * (k - 15);
    want[100 - k] = 0;
  }
  s.set_spatial_order(true);
  s.compute_forces();
  double t = 0;
  for (int k = 0; k < 50; ++k) {
    const double dt = 1e-3 * (1 + k % 7);
    s.step(dt);
    t += dt;
    for (auto& [id, v] : want) v += spin[id] * dt;
  }
  const auto file =
      std::filesystem::temp_directory_path() / ("granpipe_rotation_" + std::to_string(::getpid()));
  save_state_to(s, file);
  System<2> r = loaded_from(file);
  std::filesystem::remove(file);
  ASSERT_EQ(r.id.size(), 30u);
  for (std::size_t p = 0; p < r.id.size(); ++p) {
    EXPECT_EQ(r.rotation[p][0], want[r.id[p]]) << r.id[p];
    EXPECT_NEAR(r.rotation[p][0], spin[r.id[p]] * t, 1e-12) << r.id[p];
  }
}

// The neighbour list is built on every thread, each over its own range of particles, and
// is the same list, bit for bit, whatever the thread count: from one saved state (a sheared
// packing with tangential histories), re-sorted in space and rebuilt on 1, 2 and 3 threads.
TEST(DemSystem, TheListBuiltOnThreadsIsTheSerialOne) {
  System<2> s = sheared_square_packing(24, 4);
  const double dt = 0.2 * s.critical_time_step();
  s.compute_forces();
  for (int k = 0; k < 150; ++k) s.step(dt);
  const auto file = std::filesystem::temp_directory_path() /
                    ("granpipe_list_" + std::to_string(::getpid()) + ".bin");
  save_state_to(s, file);
  std::vector<std::vector<Pair<2>>> lists;
  for (int threads : {1, 2, 3}) {
    System<2> t = loaded_from(file);
    t.set_threads(threads);
    const auto builds = t.counters().builds;
    t.set_spatial_order(true);  // re-sorts and rebuilds at once
    t.compute_forces();
    ASSERT_EQ(t.counters().builds, builds + 1);
    lists.push_back(t.pairs());
  }
  std::filesystem::remove(file);
  std::size_t with_history = 0;
  for (const auto& p : lists[0]) with_history += p.xi.norm() > 0;
  EXPECT_GT(with_history, 300u);
  for (std::size_t q = 1; q < lists.size(); ++q) {
    ASSERT_EQ(lists[q].size(), lists[0].size());
    for (std::size_t k = 0; k < lists[0].size(); ++k) {
      const Pair<2>&a = lists[0][k], &b = lists[q][k];
      ASSERT_TRUE(a.i == b.i && a.j == b.j && a.n == b.n && a.xi == b.xi) << q << " " << k;
    }
  }
}

// A saved state loaded into a fresh system steps exactly as the original: the sheared dense
// packing below, saved after 150 steps, matches 150 further steps of the unbroken run bit for
// bit (positions, velocities, spins, contact forces and histories, neighbour builds). A
// truncated archive is refused with where it ends.
TEST(DemSystem, ASavedStateContinuesBitForBit) {
  System<2> s = sheared_square_packing(16, 6);
  const double dt = 0.2 * s.critical_time_step();
  s.compute_forces();
  for (int k = 0; k < 150; ++k) s.step(dt);
  const auto file = std::filesystem::temp_directory_path() /
                    ("granpipe_state_" + std::to_string(::getpid()) + ".bin");
  save_state_to(s, file);
  System<2> t = loaded_from(file);
  for (int k = 0; k < 150; ++k) {
    s.step(dt);
    t.step(dt);
  }
  ASSERT_GT(s.contacts(), 200u);
  ASSERT_EQ(s.x.size(), t.x.size());
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    ASSERT_EQ(s.x[k], t.x[k]) << k;
    ASSERT_EQ(s.u[k], t.u[k]) << k;
    ASSERT_EQ(s.w[k], t.w[k]) << k;
  }
  ASSERT_EQ(s.pairs().size(), t.pairs().size());
  for (std::size_t k = 0; k < s.pairs().size(); ++k) {
    ASSERT_EQ(s.pairs()[k].xi, t.pairs()[k].xi) << k;
    ASSERT_EQ(s.pairs()[k].force, t.pairs()[k].force) << k;
  }
  EXPECT_EQ(s.stress(), t.stress());
  EXPECT_EQ(s.counters().builds, t.counters().builds);
  EXPECT_EQ(s.h, t.h);
  EXPECT_EQ(s.time, t.time);

  // One flipped bit anywhere is refused: at 40 offsets spread over the file, each either
  // breaks the structure (a length, a dimension) or its section's checksum.
  {
    std::string bytes;
    {
      std::ifstream in(file, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    const auto flipped = std::filesystem::temp_directory_path() /
                         ("granpipe_state_flip_" + std::to_string(::getpid()) + ".bin");
    for (int k = 0; k < 40; ++k) {
      std::string b = bytes;
      const std::size_t at = (b.size() - 1) * static_cast<std::size_t>(k) / 39;
      b[at] = static_cast<char>(b[at] ^ (1 << (k % 8)));
      std::ofstream(flipped, std::ios::binary | std::ios::trunc) << b;
      System<2> u(cube<2>(1), Vec<2>::Zero(), Material{}, 1.0);
      try {
        ArchiveReader r(flipped);
        u.load_state(r);
        r.finish();
        ADD_FAILURE() << "a flipped bit at byte " << at << " was accepted";
      } catch (const granpipe::FileIOError& e) {
        EXPECT_NE(std::string(e.what()).find("byte "), std::string::npos) << e.what();
      }
    }
    std::filesystem::remove(flipped);
  }

  std::filesystem::resize_file(file, std::filesystem::file_size(file) / 2);
  ArchiveReader cut(file);
  try {
    t.load_state(cut);
    FAIL() << "a truncated state was accepted";
  } catch (const granpipe::FileIOError& e) {
    EXPECT_NE(std::string(e.what()).find("the file ends early"), std::string::npos) << e.what();
  }
  std::filesystem::remove(file);
}

// A block sliding at the friction limit, through the whole system: one disk in a cell 0.99
// high presses on its own periodic image (overlap 0.01) and the cell is sheared, so the image
// above slides past it at gamma-dot h_yy. Its inertia is made huge so that it cannot roll.
// The tangential force grows as kt times the slid distance until it reaches mu Fn; from then
// on it stays there exactly, while the disk itself feels no net force.
TEST(DemSystem, ABlockSlidesAtTheFrictionLimit) {
  Material m;
  m.kn = 1e4;
  m.kt = 1e4;
  m.mu = 0.5;
  Mat<2> h;
  h << 3, 0, 0, 0.99;
  System<2> s(h, Vec<2>::Zero(), m, 0.05);
  s.add(1, Vec<2>(1.5, 0.5), 0.5);
  s.inertia[0] = 1e12;
  const double rate = 1e-2, dt = 0.05 * s.critical_time_step();
  s.L(0, 1) = rate;
  s.compute_forces();
  ASSERT_EQ(s.pairs().size(), 1u);
  double slid = 0;
  bool sliding = false;
  for (int k = 0; k < 20000; ++k) {
    s.step(dt);
    const Pair<2>& p = s.pairs()[0];
    const Vec<2> l = s.x[0] + s.h * p.n.cast<double>() - s.x[0];
    const Vec<2> n = l.normalized();
    const double fn = p.force.dot(n), ft = std::abs(p.force[0] * n[1] - p.force[1] * n[0]);
    slid += rate * s.h(1, 1) * dt;  // the image's tangential velocity is L h n
    ASSERT_NEAR(fn, m.kn * p.overlap, 1e-9 * fn) << k;
    ASSERT_LE(ft, m.mu * fn * (1 + 1e-12)) << k;
    if (!sliding && ft >= m.mu * fn * (1 - 1e-9)) sliding = true;
    if (!sliding) {
      ASSERT_NEAR(ft, m.kt * slid, 2e-3 * m.kt * slid) << k;
    } else {
      ASSERT_NEAR(ft, m.mu * fn, 1e-9 * fn) << k;  // at the limit, exactly
    }
    ASSERT_NEAR(s.f[0].norm(), 0.0, 1e-9 * fn) << "an image's forces cancel on the disk";
  }
  EXPECT_TRUE(sliding);
  EXPECT_GT(slid, 2 * m.mu * m.kn * 0.01 / m.kt) << "slid well past the elastic range";
}

// The step's largest move is the largest |u| dt of the step, and NaN when any speed is not
// finite, whichever thread's range holds it (the blow-up check reads it); with the NaN in
// the first particle, the last, or none.
TEST(DemSystem, TheLargestMoveIsExactAndNaNSticky) {
  for (const int threads : {1, 2})
    for (const int bad : {-1, 0, 99}) {
      Material m;
      m.kn = 1e4;
      System<2> s(cube<2>(1000), Vec<2>::Zero(), m, 0.1);
      for (int k = 0; k < 100; ++k)
        s.add(k + 1, Vec<2>(10.0 * (k % 10) + 5, 10.0 * (k / 10) + 5), 1);
      s.set_threads(threads);
      for (int k = 0; k < 100; ++k) s.u[static_cast<std::size_t>(k)] = Vec<2>(1e-3 * k, -2e-3 * k);
      if (bad >= 0) s.u[static_cast<std::size_t>(bad)][1] = std::nan("");
      s.compute_forces();
      const double dt = 1e-3;
      s.step(dt);
      if (bad >= 0) {
        EXPECT_TRUE(std::isnan(s.last_step_largest_move())) << threads << " " << bad;
      } else {
        const Vec<2> fastest(1e-3 * 99, -2e-3 * 99);  // no contacts: no force changed it
        EXPECT_EQ(s.last_step_largest_move(), std::sqrt(fastest.squaredNorm()) * dt) << threads;
      }
    }
}
