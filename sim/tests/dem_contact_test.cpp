// The contact law alone: exact cases.
#include <gtest/gtest.h>

#include "granpipe_sim/dem/contact_law.hpp"

using namespace granpipe::sim::dem;

// A contact pressed to a fixed overlap and sheared at a constant rate: the tangential force
// grows as kt vt t until it reaches mu Fn, then stays there exactly (a block sliding at the
// friction limit), and reverses at once with the motion's direction only after unloading.
TEST(ContactLaw, TangentialForceGrowsThenSlidesAtTheFrictionLimit) {
  Material m;
  m.kn = 1000;
  m.kt = 800;
  m.mu = 0.4;
  ContactKinematics<2> k{{1.9, 0}, 1.0, 1.0, {0, 0.01}, 0.5};  // overlap 0.1, sliding in +y
  Vec<2> xi = Vec<2>::Zero();
  const double dt = 1e-3, fn = m.kn * 0.1, cap = m.mu * fn;
  bool slid = false;
  for (int s = 1; s <= 10000; ++s) {
    const auto cf = contact_force(k, xi, dt, m);
    EXPECT_NEAR(cf.on_j[0], fn, 1e-9);            // the overlap 2 - 1.9 rounds
    const double elastic = m.kt * 0.01 * dt * s;  // kt * accumulated tangential displacement
    if (elastic < cap * (1 - 1e-9)) {
      EXPECT_NEAR(cf.on_j[1], -elastic, 1e-9) << s;  // opposes j's motion
      EXPECT_FALSE(cf.sliding);
    } else if (elastic > cap * (1 + 1e-9)) {
      EXPECT_NEAR(cf.on_j[1], -cap, 1e-12) << s;
      EXPECT_TRUE(cf.sliding);
      slid = true;
    }
  }
  EXPECT_TRUE(slid);
  // Reversing the motion: the spring unloads from -cap through zero (no jump to +cap).
  k.v_rel = {0, -0.01};
  const auto back = contact_force(k, xi, dt, m);
  EXPECT_NEAR(back.on_j[1], -cap + m.kt * 0.01 * dt, 1e-12);
}

TEST(ContactLaw, NoForceAndHistoryResetApart) {
  Material m;
  Vec<3> xi(0.1, 0.2, 0.3);
  ContactKinematics<3> k{{2.5, 0, 0}, 1.0, 1.0, {0, 0, 0}, 1.0};
  const auto cf = contact_force(k, xi, 1e-3, m);
  EXPECT_EQ(cf.on_j.norm(), 0.0);
  EXPECT_EQ(xi.norm(), 0.0);
  EXPECT_LT(cf.overlap, 0);
}

// Dashpots never pull: a fast separation with strong damping gives zero, not attraction.
TEST(ContactLaw, NormalDashpotNeverPulls) {
  Material m;
  m.kn = 1;
  m.gn = 1.0;
  ContactKinematics<2> k{{1.99, 0}, 1.0, 1.0, {100, 0}, 1.0};
  Vec<2> xi = Vec<2>::Zero();
  EXPECT_EQ(contact_force(k, xi, 1e-3, m).on_j[0], 0.0);
}

// The history follows the contact's rotation: it stays in the tangent plane, at its length.
TEST(ContactLaw, HistoryIsRotatedIntoTheCurrentTangentPlane) {
  Material m;
  m.kt = 1;
  m.mu = 1e9;
  Vec<2> xi(0, 0.05);  // tangential for a contact along x
  ContactKinematics<2> k{Vec<2>(1.9, 0), 1.0, 1.0, {0, 0}, 1.0};
  const double c = std::cos(0.3), s = std::sin(0.3);
  k.branch = Vec<2>(1.9 * c, 1.9 * s);  // the pair turned by 0.3 rad
  contact_force(k, xi, 1e-3, m);
  EXPECT_NEAR(xi.dot(k.branch.normalized()), 0.0, 1e-15);
  EXPECT_NEAR(xi.norm(), 0.05, 1e-15);
}

// The same at the small turns of a real step (1e-8 to 0.05 rad), in 2D and 3D: the history
// is tangent and keeps its length to rounding, and equals the projection-and-rescaling
// computed here to a few ulps.
TEST(ContactLaw, SmallTurnsKeepTheHistorysLengthToRounding) {
  Material m;
  m.kt = 1;
  m.mu = 1e9;
  for (double angle : {1e-8, 1e-5, 1e-3, 0.0099, 0.01, 0.0101, 0.05}) {
    {
      Vec<2> xi(0, 0.05);
      ContactKinematics<2> k{
          Vec<2>(1.9 * std::cos(angle), 1.9 * std::sin(angle)), 1.0, 1.0, {0, 0}, 1.0};
      const Vec<2> n = k.branch.normalized();
      Vec<2> ref = xi - xi.dot(n) * n;
      ref *= std::sqrt(xi.squaredNorm() / ref.squaredNorm());
      contact_force(k, xi, 0.0, m);  // dt = 0: the rotation alone
      EXPECT_NEAR(xi.dot(n), 0.0, 1e-17) << angle;
      EXPECT_NEAR(xi.norm(), 0.05, 2e-17) << angle;
      EXPECT_NEAR((xi - ref).norm(), 0.0, 4e-17) << angle;
    }
    {
      Vec<3> xi(0, 0.03, 0.04);  // length 0.05, tangential for a contact along x
      const Vec<3> axis = Vec<3>(0, 1, -1).normalized();
      const Vec<3> b = 1.9 * (Eigen::AngleAxisd(angle, axis) * Vec<3>(1, 0, 0));
      ContactKinematics<3> k{b, 1.0, 1.0, Vec<3>::Zero(), 1.0};
      const Vec<3> n = b.normalized();
      Vec<3> ref = xi - xi.dot(n) * n;
      ref *= std::sqrt(xi.squaredNorm() / ref.squaredNorm());
      contact_force(k, xi, 0.0, m);
      EXPECT_NEAR(xi.dot(n), 0.0, 1e-17) << angle;
      EXPECT_NEAR(xi.norm(), 0.05, 2e-17) << angle;
      EXPECT_NEAR((xi - ref).norm(), 0.0, 4e-17) << angle;
    }
  }
}
