#include <gtest/gtest.h>

#include "granpipe/cell.hpp"

using namespace granpipe;
using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;

TEST(CellTest, OrthogonalWrapAndMinimumImage2D) {
  const Cell c = Cell::orthogonal(2, V3(-1, 0, 0), V3(9, 5, 0), {true, true, false});
  EXPECT_DOUBLE_EQ(c.volume(), 50.0);
  V2 x(10.5, -0.5);
  const auto n = c.wrap<2>(x);
  EXPECT_NEAR(x[0], 0.5, 1e-12);
  EXPECT_NEAR(x[1], 4.5, 1e-12);
  EXPECT_EQ(n[0], 1);
  EXPECT_EQ(n[1], -1);
  EXPECT_TRUE(c.unwrap<2>(x, n).isApprox(V2(10.5, -0.5)));
  V2 d(8.0, -3.0);
  const auto m = c.min_image<2>(d);
  EXPECT_NEAR(d[0], -2.0, 1e-12);
  EXPECT_NEAR(d[1], 2.0, 1e-12);
  EXPECT_EQ(m[0], -1);
  EXPECT_EQ(m[1], 1);
}

TEST(CellTest, TriclinicMinimumImageUsesTheTiltedVectors) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  h << 10, 3, 0, 0, 8, 0, 0, 0, 1;  // a = (10,0), b = (3,8)
  const Cell c(2, h, V3::Zero(), {true, true, false});
  EXPECT_FALSE(c.is_orthogonal());
  EXPECT_DOUBLE_EQ(c.volume(), 80.0);
  V2 d(3.5, 7.9);  // almost exactly b
  const auto n = c.min_image<2>(d);
  EXPECT_EQ(n[0], 0);
  EXPECT_EQ(n[1], -1);
  EXPECT_NEAR(d[0], 0.5, 1e-12);
  EXPECT_NEAR(d[1], -0.1, 1e-12);
}

TEST(CellTest, NonPeriodicAxesNeverWrap3D) {
  const Cell c = Cell::orthogonal(3, V3::Zero(), V3(1, 1, 1), {true, false, true});
  V3 x(1.25, 7.0, -0.25);
  const auto n = c.wrap<3>(x);
  EXPECT_EQ(n[1], 0);
  EXPECT_DOUBLE_EQ(x[1], 7.0);
  EXPECT_NEAR(x[0], 0.25, 1e-12);
  EXPECT_NEAR(x[2], 0.75, 1e-12);
}

TEST(CellTest, HugeCoordinateOffsetsKeepRelativePrecision) {
  // A cell far from the origin: separations must not lose more than the offset's ulp.
  const double off = 1e8;
  const Cell c =
      Cell::orthogonal(2, V3(off, off, 0), V3(off + 100, off + 100, 0), {true, true, false});
  V2 d = V2(off + 99.75, off) - V2(off + 0.25, off);
  c.min_image<2>(d);
  EXPECT_NEAR(d[0], -0.5, 1e-7);
}

TEST(CellTest, RefusesSingularAndBadDimension) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  h(0, 0) = 1;
  h(1, 0) = 1;
  EXPECT_THROW(Cell(2, h, V3::Zero(), {true, true, false}), InputError);
  EXPECT_THROW(Cell(4, Eigen::Matrix3d::Identity(), V3::Zero(), {true, true, true}), InputError);
}

// A tilt flip (xy -> xy - lx, LAMMPS's flip yes) is a change of basis of one lattice:
// h' = h M with M integer and det 1. Differenced cells must be taken in one basis.
TEST(CellTest, AFlippedTiltIsTheSameLatticeInAnotherBasis) {
  Eigen::Matrix3d h;
  h << 10, 4.9, 0, 0, 8, 0, 0, 0, 1;
  const Cell before(2, h, V3(1, 2, 0), {true, true, false});
  Eigen::Matrix3d flipped = h;
  flipped(0, 1) = 4.95 - 10;  // a little more shear, then the flip
  const Cell after(2, flipped, V3(1, 2, 0), {true, true, false});
  const Eigen::Matrix3i m = after.basis_change_towards(before);
  EXPECT_EQ(m(0, 1), 1);
  EXPECT_EQ(m(0, 0), 1);
  EXPECT_EQ(m(1, 1), 1);
  EXPECT_EQ(m(1, 0), 0);
  const Cell same = after.in_basis_of(before);
  EXPECT_NEAR(same.h()(0, 1), 4.95, 1e-12);
  EXPECT_NEAR(same.volume(), after.volume(), 1e-12);
  EXPECT_EQ(same.origin(), after.origin());
  // The same cell, or one deformed a little, needs no change.
  EXPECT_EQ(before.basis_change_towards(before), Eigen::Matrix3i::Identity());
  EXPECT_EQ(before.basis_change_towards(Cell(2, h * 1.01, V3::Zero(), {true, true, false})),
            Eigen::Matrix3i::Identity());
  // 3D: flips in xy, xz and yz at once (xz flips by the x vector, yz by the y vector).
  Eigen::Matrix3d h3;
  h3 << 10, 4.9, -4.8, 0, 9, 4.4, 0, 0, 8;
  Eigen::Matrix3i flip3;
  flip3 << 1, -1, 1, 0, 1, -1, 0, 0, 1;
  const Cell a3(3, h3, V3::Zero(), {true, true, true});
  const Cell b3(3, h3 * flip3.cast<double>(), V3::Zero(), {true, true, true});
  EXPECT_TRUE(b3.in_basis_of(a3).h().isApprox(h3, 1e-12));
  EXPECT_EQ(b3.basis_change_towards(a3) * flip3, Eigen::Matrix3i::Identity());
  // A non-periodic axis is never recombined.
  const Cell open_y(2, flipped, V3::Zero(), {true, false, false});
  EXPECT_EQ(open_y.basis_change_towards(before), Eigen::Matrix3i::Identity());
}
