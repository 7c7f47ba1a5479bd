// The force pass's block kernel (contact_lanes.cpp) against the reference, contact_force a
// pair at a time: the same bits, for every law and branch, after hundreds of steps of dense
// sheared packings whose contacts open, close, slide and rebuild.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "granpipe_sim/dem/system.hpp"
#include "same_bits.hpp"

using namespace granpipe::sim::dem;

namespace {

using test::same;

/// Every particle's position, velocity, spin, force and torque the same bits in a and b
/// (the first that differs named).
template <int D>
::testing::AssertionResult same_particles(const System<D>& a, const System<D>& b) {
  if (a.x.size() != b.x.size()) return ::testing::AssertionFailure() << "particle counts differ";
  for (std::size_t k = 0; k < a.x.size(); ++k)
    if (!same(a.x[k], b.x[k]) || !same(a.u[k], b.u[k]) || !same(a.w[k], b.w[k]) ||
        !same(a.f[k], b.f[k]) || !same(a.torque[k], b.torque[k]))
      return ::testing::AssertionFailure() << "particle " << k << " differs";
  return ::testing::AssertionSuccess();
}

/// A jittered lattice of spacing 1 in a periodic cube of side n, radii 0.52 +- 0.05 (they
/// overlap), random velocities and spins, under simple shear: every branch of the law is
/// taken (opening and closing contacts, sliding, dashpots pulling the force to zero). The
/// origin far from zero puts large coordinates through the branch vectors.
template <int D>
System<D> shaken_packing(const Material& m, int n, std::uint64_t seed) {
  Vec<D> origin = Vec<D>::Constant(1e6);
  System<D> s(Mat<D>::Identity() * n, origin, m, 0.1);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.05, 0.05), speed(-0.05, 0.05);
  int id = 0;
  Eigen::Matrix<int, D, 1> c = Eigen::Matrix<int, D, 1>::Zero();
  const int cells = D == 2 ? n * n : n * n * n;
  for (int k = 0; k < cells; ++k) {
    int rest = k;
    for (int a = 0; a < D; ++a) {
      c[a] = rest % n;
      rest /= n;
    }
    Vec<D> x = origin;
    for (int a = 0; a < D; ++a) x[a] += c[a] + 0.5 + jitter(rng);
    const std::size_t p = s.add(++id, x, 0.52 + jitter(rng));
    for (int a = 0; a < D; ++a) s.u[p][a] = speed(rng);
    for (Eigen::Index a = 0; a < s.w[p].size(); ++a) s.w[p][a] = 10 * speed(rng);
  }
  // A velocity gradient with every row full (the order of its product with the branch
  // matters to the bits): shear, compression along one axis, a little spin.
  s.L(0, 1) = 2e-3;
  s.L(0, 0) = -1e-3;
  s.L(1, 0) = 5e-4;
  s.L(D - 1, D - 1) = 1e-3;
  if constexpr (D == 3) {
    s.L(0, 2) = 7e-4;
    s.L(1, 2) = -3e-4;
    s.L(2, 0) = 2e-4;
  }
  return s;
}

struct Case {
  std::string name;
  Material material;
};

std::vector<Case> laws() {
  std::vector<Case> out;
  Material linear;
  linear.kn = 1e4;
  linear.kt = 1e4;
  linear.mu = 0.5;
  out.push_back({"linear, no dashpots", linear});
  Material damped = linear;
  damped.gn = 0.1;
  out.push_back({"linear, normal dashpot", damped});
  damped.gt = 0.05;
  out.push_back({"linear, both dashpots", damped});
  Material only_gt = linear;
  only_gt.gt = 0.2;
  out.push_back({"linear, tangential dashpot only", only_gt});
  Material frictionless = damped;
  frictionless.mu = 0;
  out.push_back({"linear, frictionless", frictionless});
  Material slippery = damped;
  slippery.mu = 0.01;
  slippery.kt = 0.5e4;
  out.push_back({"linear, mostly sliding", slippery});
  Material no_spring = damped;
  no_spring.kt = 0;  // left to the reference by the force pass: the same either way
  out.push_back({"linear, kt = 0", no_spring});
  Material hertz;
  hertz.model = ContactModel::kHertz;
  hertz.youngs_modulus = 1e5;
  hertz.poisson_ratio = 0.3;
  hertz.mu = 0.5;
  hertz.restitution = 1.0;
  out.push_back({"hertz, elastic", hertz});
  hertz.restitution = 0.5;
  out.push_back({"hertz, restitution 0.5", hertz});
  hertz.mu = 0.05;
  out.push_back({"hertz, mostly sliding", hertz});
  return out;
}

template <int D>
void expect_same_runs(const Case& c, int threads, bool track, int steps) {
  SCOPED_TRACE(c.name + ", D = " + std::to_string(D) + ", threads " + std::to_string(threads) +
               (track ? ", tracked" : ""));
  auto run = [&](bool lanes) {
    System<D> s = shaken_packing<D>(c.material, D == 2 ? 20 : 8, 11);
    s.set_threads(threads);
    s.set_spatial_order(true);
    s.set_track_unbalance(track);
    s.set_contact_lanes(lanes);
    const double dt = 0.2 * s.critical_time_step();
    s.compute_forces();
    for (int k = 0; k < steps; ++k) s.step(dt);
    return s;
  };
  const System<D> a = run(true), b = run(false);
  ASSERT_GT(a.contacts(), a.x.size());
  ASSERT_GT(a.counters().builds, 1);
  ASSERT_EQ(a.id, b.id);
  ASSERT_TRUE(same_particles(a, b));
  ASSERT_EQ(a.pairs().size(), b.pairs().size());
  std::size_t sliding = 0;  // contacts at the friction limit: the law's slip branch ran
  for (std::size_t k = 0; k < a.pairs().size(); ++k) {
    const Pair<D>&p = a.pairs()[k], &q = b.pairs()[k];
    ASSERT_TRUE(same(p.xi, q.xi)) << k;
    ASSERT_TRUE(same(p.force, q.force)) << k;
    ASSERT_TRUE(same(p.overlap, q.overlap)) << k;
    if (p.overlap > 0) {
      const Vec<D> n = (a.x[static_cast<std::size_t>(p.j)] + a.h * p.n.template cast<double>() -
                        a.x[static_cast<std::size_t>(p.i)])
                           .normalized();
      const double fn = p.force.dot(n);
      sliding += (p.force - fn * n).norm() >= c.material.mu * fn * (1 - 1e-9) && fn > 0;
    }
  }
  if (c.material.mu > 0 && c.material.kt > 0) {
    EXPECT_GT(sliding, 0u);
  }
  EXPECT_TRUE(same(a.stress(), b.stress()));
  EXPECT_TRUE(same(a.stiffness(), b.stiffness()));
  EXPECT_TRUE(same(a.elastic_energy(), b.elastic_energy()));
  EXPECT_EQ(a.contacts(), b.contacts());
  EXPECT_TRUE(same(a.unbalanced_force_ratio(), b.unbalanced_force_ratio()));
}

}  // namespace

TEST(ContactLanes, EveryLawGivesTheReferencesBitsIn2D) {
  for (const Case& c : laws())
    for (const int threads : {1, 2}) expect_same_runs<2>(c, threads, threads == 2, 300);
}

TEST(ContactLanes, EveryLawGivesTheReferencesBitsIn3D) {
  for (const Case& c : laws()) expect_same_runs<3>(c, 1, true, 150);
  expect_same_runs<3>(laws()[2], 2, false, 150);
}

// The extremes: an empty cell, one particle touching its own images, two coincident
// particles (d2 = 0: no force, as the reference), a pair at rest exactly at its reach, and a
// NaN spin that spreads through its contacts: each state the same through both paths.
TEST(ContactLanes, ExtremesGiveTheReferencesBits) {
  Material m;
  m.kn = 1e4;
  m.kt = 1e4;
  m.mu = 0.5;
  m.gn = 0.1;
  auto both = [&](auto&& fill, int steps) {
    auto run = [&](bool lanes) {
      System<2> s(Mat<2>::Identity() * 4, Vec<2>::Zero(), m, 0.1);
      fill(s);
      s.set_contact_lanes(lanes);
      s.set_track_unbalance(true);
      s.compute_forces();
      for (int k = 0; k < steps; ++k) s.step(1e-3);
      return s;
    };
    System<2> a = run(true), b = run(false);
    EXPECT_EQ(a.x.size(), b.x.size());
    EXPECT_EQ(a.pairs().size(), b.pairs().size());
    if (a.x.size() != b.x.size() || a.pairs().size() != b.pairs().size()) return a;
    EXPECT_TRUE(same_particles(a, b));
    for (std::size_t k = 0; k < a.pairs().size(); ++k) {
      EXPECT_TRUE(same(a.pairs()[k].force, b.pairs()[k].force)) << k;
      EXPECT_TRUE(same(a.pairs()[k].xi, b.pairs()[k].xi)) << k;
    }
    EXPECT_TRUE(same(a.stress(), b.stress()));
    EXPECT_TRUE(same(a.unbalanced_force_ratio(), b.unbalanced_force_ratio()));
    return a;
  };
  both([](System<2>&) {}, 3);
  const System<2> own = both([](System<2>& s) { s.add(1, Vec<2>(2, 2), 2.1); }, 3);
  EXPECT_GT(own.contacts(), 0u);
  const System<2> coincident = both(
      [](System<2>& s) {
        s.add(1, Vec<2>(1, 1), 0.5);
        s.add(2, Vec<2>(1, 1), 0.5);
      },
      1);
  EXPECT_EQ(coincident.f[0], Vec<2>::Zero());
  both(
      [](System<2>& s) {
        s.add(1, Vec<2>(1, 1), 0.5);
        s.add(2, Vec<2>(2, 1), 0.5);  // |branch| = ri + rj exactly
      },
      2);
  const System<2> nan = both(
      [](System<2>& s) {
        for (int k = 0; k < 4; ++k) s.add(k + 1, Vec<2>(0.5 + 0.95 * k, 1), 0.5);
        s.w[1][0] = std::numeric_limits<double>::quiet_NaN();
      },
      3);
  EXPECT_TRUE(std::isnan(nan.u[2][0]) || std::isnan(nan.u[2][1]));
}
