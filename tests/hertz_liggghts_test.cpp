// granpipe's Hertz-Mindlin model against Debian's LIGGGHTS 3.8 (`model hertz tangential
// history`) on the same oblique collision of two spheres (tests/liggghts/hertz_pair.in, run by
// make_scenes.sh): the trajectories, velocities and spins agree through the contact and after,
// to rounding.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "granpipe_io/lammps_source.hpp"
#include "granpipe_io/open_source.hpp"
#include "granpipe_sim/dem/system.hpp"
#include "liggghts_scene.hpp"

using namespace granpipe;
using namespace granpipe::sim::dem;

namespace {

struct Worst {
  double position = 0, velocity = 0, spin = 0;
};

/// Steps granpipe's system beside LIGGGHTS's frames (every 500 steps of 1e-8 s) and returns
/// the largest differences: of positions over the smaller radius, of velocities over the
/// impact speed, of spins over the impact speed over the smaller radius.
Worst against_liggghts(double restitution, Vec<3>* final_velocity_2) {
  auto src = io::open_source("liggghts", std::string(LIGGGHTS_SCENES_DIR) + "/hertz_pair_" +
                                             (restitution == 1 ? "1.0" : "0.5") + ".dump");
  Material m;
  m.model = ContactModel::kHertz;
  m.youngs_modulus = 5e6;
  m.poisson_ratio = 0.45;
  m.restitution = restitution;
  m.hertz_tangential_damping = false;
  m.mu = 0.3;
  m.density = 2500;
  System<3> s(Mat<3>::Identity() * 0.01, Vec<3>::Zero(), m, 0.0002);
  const Frame f0 = src->read(0, io::ColumnRequest{});
  const auto x0 = f0.particles.column("position").values<double>();
  const auto r0 = f0.particles.column("radius").values<double>();
  const auto v0 = f0.particles.column("velocity").values<double>();
  for (std::size_t k = 0; k < 2; ++k) {
    s.add(static_cast<std::int64_t>(k + 1), Vec<3>(x0[3 * k], x0[3 * k + 1], x0[3 * k + 2]), r0[k]);
    s.u[k] = Vec<3>(v0[3 * k], v0[3 * k + 1], v0[3 * k + 2]);
  }
  const double impact = (s.u[1] - s.u[0]).norm(), r_min = 0.0004, dt = 1e-8;
  s.compute_forces();
  Worst w;
  bool touched = false;
  for (std::int64_t k = 1; k < src->info().frames; ++k) {
    for (int q = 0; q < 500; ++q) {
      s.step(dt);
      touched = touched || s.contacts() > 0;
    }
    const Frame f = src->read(k, io::ColumnRequest{});
    const auto x = f.particles.column("position").values<double>();
    const auto v = f.particles.column("velocity").values<double>();
    const auto o = f.particles.column("angular_velocity").values<double>();
    // granpipe's leapfrog holds velocities half a step behind the positions; LIGGGHTS's
    // velocity Verlet holds them at the positions' time: the half kick puts them side by side.
    for (std::size_t p = 0; p < 2; ++p)
      for (int a = 0; a < 3; ++a) {
        const std::size_t c = 3 * p + static_cast<std::size_t>(a);
        const double up = s.u[p][a] + s.f[p][a] * dt / (2 * s.m[p]);
        const double wp = s.w[p][a] + s.torque[p][a] * dt / (2 * s.inertia[p]);
        w.position = std::max(w.position, std::abs(s.x[p][a] - x[c]) / r_min);
        w.velocity = std::max(w.velocity, std::abs(up - v[c]) / impact);
        w.spin = std::max(w.spin, std::abs(wp - o[c]) * r_min / impact);
      }
    *final_velocity_2 = Vec<3>(v[3], v[4], v[5]);
  }
  EXPECT_TRUE(touched);
  EXPECT_EQ(s.contacts(), 0u) << "apart at the end";
  return w;
}

}  // namespace

// Elastic and damped: positions, velocities and spins at every 500th step agree to 1e-9 of
// their scales (3e-11 is seen: the same law, the same contact point r - delta/2, and
// integrators that differ only in where the velocities are held). With the lever arms at the
// full radii they differed by 3e-3; and the collision was not a graze: sphere 2 left with a
// changed velocity.
TEST(HertzLiggghts, AnObliqueCollisionMatchesLiggghts) {
  for (const double e : {1.0, 0.5}) {
    Vec<3> v2;
    const Worst w = against_liggghts(e, &v2);
    EXPECT_LT(w.velocity, 1e-9) << "restitution " << e;
    EXPECT_LT(w.spin, 1e-9) << "restitution " << e;
    EXPECT_LT(w.position, 1e-9) << "restitution " << e;
    EXPECT_GT((v2 - Vec<3>(-0.5, -0.1, 0.05)).norm(), 0.3) << "restitution " << e;
    std::printf("restitution %.1f: worst velocity %.2e, spin %.2e, position %.2e\n", e, w.velocity,
                w.spin, w.position);
  }
}

// A dense packing: granpipe's system built on the last frame of LIGGGHTS's 1,000-sphere scene
// (tests/liggghts/gran3d.in: Hertz, E 5e6, nu 0.45, restitution 1, so a contact's normal force
// is its geometry's alone) finds every contact LIGGGHTS lists, with LIGGGHTS's normal force
// (its contact force along the normal; the tangential part carries a history granpipe's
// fresh system has not got) to the 6 digits its contact dump prints. Contacts across the
// periodic boundary carry the cell's 6-digit bounds as well: their overlaps, about 1e-5 of
// the cell, are known to 2e-6 of it, hence their looser bound.
TEST(HertzLiggghts, ADensePackingsNormalForcesAreLiggghts) {
  auto src = test::open_liggghts_scene("all");
  const Frame f = src->read(src->info().frames - 1, io::ColumnRequest{});
  Material m;
  m.model = ContactModel::kHertz;
  m.youngs_modulus = 5e6;
  m.poisson_ratio = 0.45;
  m.restitution = 1.0;
  m.mu = 0.5;
  m.density = 2500;
  const Mat<3> h = f.info.cell.h();
  System<3> s(h, f.info.cell.origin(), m, 0.0002);
  const auto x = f.particles.column("position").values<double>();
  const auto r = f.particles.column("radius").values<double>();
  for (std::size_t k = 0; k < f.particles.rows(); ++k)
    s.add(static_cast<std::int64_t>(k), Vec<3>(x[3 * k], x[3 * k + 1], x[3 * k + 2]), r[k]);
  s.compute_forces();  // no step yet: no tangential history, no tangential force
  struct Ours {
    Vec<3> force;  // along the normal only
    bool across;   // through a periodic image
  };
  std::map<std::pair<std::int64_t, std::int64_t>, Ours> ours;
  for (const Pair<3>& p : s.pairs())
    if (p.overlap > 0)
      ours[{std::min(s.id[p.i], s.id[p.j]), std::max(s.id[p.i], s.id[p.j])}] = {p.force,
                                                                                !p.n.isZero()};
  const auto ci = f.contacts->column("i").values<std::int64_t>();
  const auto cj = f.contacts->column("j").values<std::int64_t>();
  const auto force = f.contacts->column("force").values<double>();
  ASSERT_GT(ci.size(), 500u);
  double worst_inside = 0, worst_across = 0;
  std::size_t across = 0;
  for (std::size_t c = 0; c < ci.size(); ++c) {
    const auto it = ours.find({std::min(ci[c], cj[c]), std::max(ci[c], cj[c])});
    ASSERT_NE(it, ours.end()) << "LIGGGHTS's contact " << ci[c] << "-" << cj[c] << " is missed";
    const Vec<3> normal = it->second.force.normalized();
    const double theirs =
        std::abs(Eigen::Map<const Eigen::Vector3d>(force.data() + 3 * c).dot(normal));
    const double rel = std::abs(it->second.force.norm() - theirs) / theirs;
    if (it->second.across) {
      worst_across = std::max(worst_across, rel);
      ++across;
    } else {
      worst_inside = std::max(worst_inside, rel);
    }
  }
  EXPECT_EQ(ours.size(), ci.size()) << "no contact LIGGGHTS lacks";
  EXPECT_GT(across, 10u);
  EXPECT_LT(worst_inside, 1e-5) << "6 printed digits";
  EXPECT_LT(worst_across, 0.1);
  std::printf("%zu contacts (%zu across the boundary): normal forces within %.1e (%.1e across)\n",
              ci.size(), across, worst_inside, worst_across);
}
