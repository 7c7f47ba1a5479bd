// The step's vectorised kick and drift (src/dem/kick_drift.cpp) against the loop it
// replaced, written here as the oracle with Eigen's own operations: the same bits for every
// variant (FIRE's mix or stop, local damping on or off, the build tracked or not) in 2D and
// 3D, through whichever vector width this CPU runs, with particles at rest (no damping
// then), huge coordinates, a NaN speed, and ranges that start and end anywhere.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "../src/dem/kick_drift.hpp"
#include "granpipe_sim/dem/types.hpp"
#include "same_bits.hpp"

using namespace granpipe::sim::dem;

namespace {

using test::same;

template <int D>
struct Particles {
  std::vector<Vec<D>> x, u, f, x0;
  std::vector<Spin<D>> w, torque, rotation;
  std::vector<double> m, inertia, r;
};

template <int D>
Particles<D> random_particles(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1), size(0.5, 1.5);
  Particles<D> p;
  for (std::size_t k = 0; k < n; ++k) {
    Vec<D> x, u, f, x0;
    Spin<D> w, t, rot;
    for (int a = 0; a < D; ++a) {
      x[a] = 1e7 + 100 * unit(rng);         // far from the origin: large coordinates
      u[a] = k % 7 == 0 ? 0.0 : unit(rng);  // some at rest: not damped
      f[a] = unit(rng);
      x0[a] = x[a] + 0.01 * unit(rng);
    }
    for (Eigen::Index a = 0; a < w.size(); ++a) {
      w[a] = k % 5 == 0 ? 0.0 : unit(rng);
      t[a] = unit(rng);
      rot[a] = unit(rng);
    }
    p.x.push_back(x);
    p.u.push_back(u);
    p.f.push_back(f);
    p.x0.push_back(x0);
    p.w.push_back(w);
    p.torque.push_back(t);
    p.rotation.push_back(rot);
    const double r = size(rng);
    p.r.push_back(r);
    p.m.push_back(r * r);
    p.inertia.push_back(0.5 * r * r * r * r);
  }
  return p;
}

/// The loop kick_drift replaced (System::step before 2026-12-24), on [lo, hi).
template <int D>
KickDriftSums oracle(Particles<D>& s, const KickDrift<D>& k) {
  const double alpha = k.alpha, dt = k.dt;
  auto damped = [alpha](double force, double vel) {
    return alpha > 0 && vel != 0 ? force - alpha * std::copysign(std::abs(force), vel) : force;
  };
  const Mat<D> M = k.M, F = k.F;
  const Vec<D> origin = k.origin;
  double largest = 0, worst = 0, rmax = 0;
  for (std::size_t p = k.lo; p < k.hi; ++p) {
    const double dt_m = dt / s.m[p], dt_i = dt / s.inertia[p];
    if (k.mix == MixKind::kStop) {
      s.u[p].setZero();
      s.w[p].setZero();
    } else if (k.mix == MixKind::kMix) {
      for (int a = 0; a < D; ++a) s.u[p][a] = k.keep * s.u[p][a] + k.scale * s.f[p][a];
    }
    const Vec<D> d = s.x[p] - origin;
    const Vec<D> d0 = k.track ? Vec<D>(s.x0[p] - origin) : Vec<D>::Zero();
    double m2 = 0, off2 = 0;
    for (int a = 0; a < D; ++a) {
      const double ua = s.u[p][a] + damped(s.f[p][a], s.u[p][a]) * dt_m;
      s.u[p][a] = ua;
      const double xa = origin[a] + M.row(a).dot(d) + ua * dt;
      s.x[p][a] = xa;
      m2 += ua * ua;
      const double off = xa - origin[a] - F.row(a).dot(d0);
      off2 += off * off;
    }
    for (int a = 0; a < s.w[p].size(); ++a) {
      s.w[p][a] += damped(s.torque[p][a], s.w[p][a]) * dt_i;
      s.rotation[p][a] += s.w[p][a] * dt;
    }
    if (!(m2 <= largest)) largest = std::isnan(largest) ? largest : m2;
    worst = std::max(worst, off2);
    rmax = std::max(rmax, s.r[p]);
  }
  return {largest, k.track ? worst : 0.0, rmax};
}

template <int D>
void expect_the_oracles_bits(bool with_nan) {
  const std::size_t n = 1001;
  Particles<D> a = random_particles<D>(n, 7);
  if (with_nan) a.u[500][D - 1] = std::numeric_limits<double>::quiet_NaN();
  KickDrift<D> k;
  Mat<D> L = Mat<D>::Zero();
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) L(i, j) = 1e-3 * (1 + i) * (j == i ? -1 : 0.5 + j);
  k.dt = 1e-3;
  k.M = Mat<D>::Identity() + L * k.dt;
  k.F = k.M * Mat<D>::Identity() * 1.0001;
  k.origin = Vec<D>::Constant(-3.25);
  for (const MixKind mix : {MixKind::kNone, MixKind::kMix, MixKind::kStop})
    for (const double alpha : {0.0, 0.7})
      for (const bool track : {false, true})
        for (const auto& [lo, hi] :
             {std::pair<std::size_t, std::size_t>{0, n}, {3, 998}, {17, 18}, {5, 5}}) {
          SCOPED_TRACE(::testing::Message() << "D " << D << " mix " << static_cast<int>(mix)
                                            << " alpha " << alpha << " track " << track << " ["
                                            << lo << ", " << hi << ")" << (with_nan ? " NaN" : ""));
          Particles<D> got = a, want = a;
          k.mix = mix;
          k.keep = 0.9;
          k.scale = 0.01;
          k.alpha = alpha;
          k.track = track;
          k.lo = lo;
          k.hi = hi;
          k.x = got.x.front().data();
          k.u = got.u.front().data();
          k.f = got.f.front().data();
          k.w = got.w.front().data();
          k.rotation = got.rotation.front().data();
          k.torque = got.torque.front().data();
          k.m = got.m.data();
          k.inertia = got.inertia.data();
          k.r = got.r.data();
          k.x_at_build = track ? got.x0.front().data() : nullptr;
          const KickDriftSums g = kick_drift(k);
          const KickDriftSums o = oracle(want, k);
          EXPECT_TRUE(same(g.largest, o.largest)) << g.largest << " " << o.largest;
          // (FIRE's stop zeroes the NaN speed with the others.)
          EXPECT_EQ(std::isnan(g.largest),
                    with_nan && mix != MixKind::kStop && lo <= 500 && 500 < hi);
          if (track) {
            EXPECT_TRUE(same(g.worst, o.worst)) << g.worst << " " << o.worst;
          }
          EXPECT_TRUE(same(g.rmax, o.rmax));
          for (std::size_t p = 0; p < n; ++p)
            for (int c = 0; c < D; ++c) {
              ASSERT_TRUE(same(got.x[p][c], want.x[p][c])) << p;
              ASSERT_TRUE(same(got.u[p][c], want.u[p][c])) << p;
            }
          for (std::size_t p = 0; p < n; ++p)
            for (Eigen::Index c = 0; c < got.w[p].size(); ++c) {
              ASSERT_TRUE(same(got.w[p][c], want.w[p][c])) << p;
              ASSERT_TRUE(same(got.rotation[p][c], want.rotation[p][c])) << p;
            }
        }
}

}  // namespace

TEST(KickDrift, EveryVariantGivesTheReplacedLoopsBits) {
  expect_the_oracles_bits<2>(false);
  expect_the_oracles_bits<3>(false);
}

TEST(KickDrift, ANaNSpeedIsTheLargestAndChangesNothingElse) {
  expect_the_oracles_bits<2>(true);
  expect_the_oracles_bits<3>(true);
}
