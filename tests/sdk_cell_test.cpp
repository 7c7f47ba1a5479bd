#include <gtest/gtest.h>

#include "granpipe/cell.hpp"
#include "granpipe/morton_order.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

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

// A separation 10^12 cells long, infinite or NaN (garbage positions): the image count
// saturates or is 0, never an undefined cast (the sanitizer build checks), and finite
// separations within int's range are untouched.
TEST(CellTest, ImageCountsBeyondIntAreDefined) {
  const Cell c = Cell::orthogonal(2, {0, 0, 0}, {2.0, 3.0, 0}, {true, true, false});
  Eigen::Vector2d far(2.0e12, -3.0e12);
  const Eigen::Vector2i n = c.min_image<2>(far);
  EXPECT_EQ(n[0], -2147483647);
  EXPECT_EQ(n[1], 2147483647);
  Eigen::Vector2d bad(std::numeric_limits<double>::infinity(), 1.0);  // inf and 0 inf = NaN
  const Eigen::Vector2i m = c.min_image<2>(bad);
  EXPECT_EQ(m[0], -2147483647);
  EXPECT_EQ(m[1], 0);
  Eigen::Vector2d w(-1.0e13, 4.5);
  const Eigen::Vector2i k = c.wrap<2>(w);
  EXPECT_EQ(k[0], -2147483647);
  EXPECT_EQ(k[1], 1);
  Eigen::Vector2d near(2.0 * 1e9 + 0.5, 0.2);  // 10^9 cells: within int
  EXPECT_EQ(c.min_image<2>(near)[0], -1000000000);
  EXPECT_NEAR(near[0], 0.5, 1e-6);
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

// morton_order: a permutation of the rows given, a function of the positions alone (images and
// input order do not matter), and compact: on a 64 x 64 square lattice in a sheared periodic
// cell, every run of 64 consecutive rows spans at most 8 x 8 sites, as the Z curve's aligned
// blocks do; a walled axis and a NaN coordinate are taken without failing.
TEST(MortonOrderTest, APermutationOfTheRowsInCompactRuns) {
  const int side = 64;
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  h(0, 0) = h(1, 1) = side;
  h(0, 1) = 0.25 * side;  // sheared: the lattice follows the cell's axes
  const Cell cell(2, h, V3(-5, 7, 0), {true, true, false});
  std::vector<double> x;
  std::vector<std::size_t> rows;
  std::mt19937_64 rng(3);
  std::vector<int> order(side * side);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);  // rows in random order
  for (const int site : order) {
    const V2 f((site % side + 0.5) / side, (site / side + 0.5) / side);
    const V2 p = h.topLeftCorner<2, 2>() * f + V2(-5, 7);
    x.push_back(p[0] + ((site % 7) == 0 ? 3 * side : 0));  // some rows an image away
    x.push_back(p[1]);
    rows.push_back(rows.size());
  }
  std::vector<std::size_t> shuffled = rows;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  const auto got = morton_order<2>(x, cell, rows);
  EXPECT_EQ(morton_order<2>(x, cell, shuffled), got);  // input order does not matter
  std::vector<std::size_t> sorted = got;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, rows);
  for (std::size_t first = 0; first < got.size(); first += 64) {
    int lo[2] = {side, side}, hi[2] = {-1, -1};
    for (std::size_t k = first; k < first + 64; ++k) {
      const int site = order[got[k]];
      const int c[2] = {site % side, site / side};
      for (int a = 0; a < 2; ++a) {
        lo[a] = std::min(lo[a], c[a]);
        hi[a] = std::max(hi[a], c[a]);
      }
    }
    EXPECT_EQ(hi[0] - lo[0], 7) << first;
    EXPECT_EQ(hi[1] - lo[1], 7) << first;
  }
  // A walled axis (scaled to the rows' extent) and a coordinate that is not a number.
  const Cell walled(2, h, V3(-5, 7, 0), {true, false, false});
  x[1] = std::nan("");
  const auto w = morton_order<2>(x, walled, rows);
  std::vector<std::size_t> ws = w;
  std::sort(ws.begin(), ws.end());
  EXPECT_EQ(ws, rows);
}
