// Space cells: lattices (cocircular and cospherical points included), hand-made weighted
// cells, hidden particles, tiny periodic cells, offsets, triclinic cells, and agreement with
// void_cells where both are triangles. Each case runs through the real loader.
#include <gtest/gtest.h>
#include <granpipe/testing.hpp>

#include <cmath>
#include <random>

using namespace granpipe;
using namespace granpipe::testing;

namespace {

OutputTables run_dc(const SyntheticFrame& f, bool weighted = true,
                    const OutputTables* coord = nullptr) {
  ParamValues p;
  p.set("weighted", weighted);
  LoadedMeasure m("delaunay_cells", p);
  InputTables in;
  in.set("particles", &f.particles);
  if (coord) in.set("coordination", coord->find("particles"));
  return m.compute(f.info, in);
}

std::vector<double> areas(const OutputTables& out) {
  const auto a = out.find("cells")->column("area").values<double>();
  return {a.begin(), a.end()};
}

/// Signed area/volume of cell i from its corners x + h image: positive orientation.
double corner_volume(const SyntheticFrame& f, const OutputTables& out, std::size_t i) {
  const int d = f.info.dim;
  const auto first = out.find("cells")->column("first").values<std::int64_t>()[i];
  const auto part = out.find("vertices")->column("particle").values<std::int64_t>();
  const auto img = out.find("vertices")->column("image").values<std::int32_t>();
  const auto x = f.particles.column("position").values<double>();
  const Eigen::MatrixXd h = f.info.cell.h().topLeftCorner(d, d);
  std::vector<Eigen::VectorXd> p;
  for (int k = 0; k <= d; ++k) {
    Eigen::VectorXd v(d), s(d);
    for (int q = 0; q < d; ++q) {
      v[q] = x[part[first + k] * d + q];
      s[q] = img[(first + k) * d + q];
    }
    p.push_back(v + h * s);
  }
  Eigen::MatrixXd e(d, d);
  for (int k = 0; k < d; ++k) e.col(k) = p[k + 1] - p[0];
  return e.determinant() / (d == 2 ? 2.0 : 6.0);
}

}  // namespace

TEST(DelaunayCellsTest, HexagonalLatticeGivesTheVoidCellTriangles) {
  for (const double offset : {0.0, 1e8}) {
    const SyntheticFrame f = hexagonal_lattice(6, 6, {offset, -offset});
    const OutputTables out = run_dc(f);
    EXPECT_EQ(scalar(out, "cells"), 72.0);
    EXPECT_NEAR(scalar(out, "area_fraction"), 1.0, offset == 0 ? 1e-12 : 1e-7);
    EXPECT_EQ(scalar(out, "unused"), 0.0);
    for (std::size_t i = 0; i < 72; ++i) {
      ASSERT_NEAR(areas(out)[i], std::sqrt(3.0) / 4.0, 1e-6);
      ASSERT_NEAR(corner_volume(f, out, i), areas(out)[i], 1e-6);
    }
  }
}

TEST(DelaunayCellsTest, CocircularSquareLatticeSplitsEverySquareOnce) {
  // Four cocircular corners per square: either diagonal is Delaunay; CGAL's symbolic
  // perturbation picks one, and the 16 squares give 32 triangles of area 1/2.
  Eigen::MatrixXd x(2, 16);
  for (int k = 0; k < 16; ++k) x.col(k) << k % 4, k / 4;
  const SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {-0.5, -0.5, 0}, {3.5, 3.5, 1}, {true, true, false}), x,
                 std::vector<double>(16, 0.5));
  const OutputTables out = run_dc(f);
  EXPECT_EQ(scalar(out, "cells"), 32.0);
  for (double a : areas(out)) ASSERT_NEAR(a, 0.5, 1e-12);
}

TEST(DelaunayCellsTest, CosphericalCubicLatticeFillsTheCell) {
  Eigen::MatrixXd x(3, 27);
  for (int k = 0; k < 27; ++k) x.col(k) << k % 3, (k / 3) % 3, k / 9;
  const SyntheticFrame f =
      make_frame(Cell::orthogonal(3, {-0.5, -0.5, -0.5}, {2.5, 2.5, 2.5}, {true, true, true}), x,
                 std::vector<double>(27, 0.5));
  const OutputTables out = run_dc(f);
  EXPECT_NEAR(scalar(out, "area_sum"), 27.0, 1e-10);
  for (std::size_t i = 0; i < areas(out).size(); ++i) {
    ASSERT_GT(areas(out)[i], 1e-9);  // no flat tetrahedra
    ASSERT_NEAR(corner_volume(f, out, i), areas(out)[i], 1e-12);
  }
}

TEST(DelaunayCellsTest, HandComputedWeightedFourDiskCell) {
  // A unit square A(0,0) B(1,0) C(1,1) D(0,1). Unweighted, the corners are cocircular.
  // Heavier A and C (radius 0.6 against 0.4) pull the power diagram's dual onto the
  // diagonal AC: triangles ABC and ACD, each of area 1/2, both with corners A and C.
  Eigen::MatrixXd x(2, 4);
  x << 0, 1, 1, 0, 0, 0, 1, 1;
  const SyntheticFrame f = make_frame(
      Cell::orthogonal(2, {-5, -5, 0}, {5, 5, 1}, {false, false, false}), x, {0.6, 0.4, 0.6, 0.4});
  const OutputTables out = run_dc(f);
  ASSERT_EQ(scalar(out, "cells"), 2.0);
  const auto part = out.find("vertices")->column("particle").values<std::int64_t>();
  for (int c = 0; c < 2; ++c) {
    std::vector<std::int64_t> corners(part.begin() + 3 * c, part.begin() + 3 * c + 3);
    EXPECT_NE(std::find(corners.begin(), corners.end(), 0), corners.end());
    EXPECT_NE(std::find(corners.begin(), corners.end(), 2), corners.end());
    EXPECT_NEAR(areas(out)[c], 0.5, 1e-15);
  }
  // The mirror weights choose BD instead.
  const SyntheticFrame g = make_frame(
      Cell::orthogonal(2, {-5, -5, 0}, {5, 5, 1}, {false, false, false}), x, {0.4, 0.6, 0.4, 0.6});
  const OutputTables og = run_dc(g);
  const auto pg = og.find("vertices")->column("particle").values<std::int64_t>();
  for (int c = 0; c < 2; ++c) {
    std::vector<std::int64_t> corners(pg.begin() + 3 * c, pg.begin() + 3 * c + 3);
    EXPECT_NE(std::find(corners.begin(), corners.end(), 1), corners.end());
    EXPECT_NE(std::find(corners.begin(), corners.end(), 3), corners.end());
  }
}

TEST(DelaunayCellsTest, HandComputedThreeDiskCellAndAHiddenParticle) {
  Eigen::MatrixXd x(2, 4);
  x << 0, 1, 0, 0.05, 0, 0, 1, 0.05;
  // A tiny disk at (0.05, 0.05) inside the power cell of the large disk at the origin is
  // hidden by the weights; unweighted it is a corner.
  const SyntheticFrame f = make_frame(
      Cell::orthogonal(2, {-5, -5, 0}, {5, 5, 1}, {false, false, false}), x, {0.7, 0.3, 0.3, 0.01});
  OutputTables out = run_dc(f);
  EXPECT_EQ(scalar(out, "cells"), 1.0);
  EXPECT_EQ(scalar(out, "unused"), 1.0);
  EXPECT_NEAR(areas(out)[0], 0.5, 1e-15);
  const auto c = out.find("cells")->column("centroid").values<double>();
  EXPECT_NEAR(c[0], 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(c[1], 1.0 / 3.0, 1e-15);
  out = run_dc(f, false);
  EXPECT_EQ(scalar(out, "cells"), 3.0);
  EXPECT_EQ(scalar(out, "unused"), 0.0);
  EXPECT_NEAR(scalar(out, "area_sum"), 0.5, 1e-15);
}

TEST(DelaunayCellsTest, TinyPeriodicCellsWithOneOrTwoParticles) {
  // One disk in a 1 x 1.3 cell: its lattice of images splits into 2 triangles per cell.
  Eigen::MatrixXd x(2, 1);
  x << 0.3, 0.4;
  const SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {0, 0, 0}, {1, 1.3, 1}, {true, true, false}), x, {0.6});
  const OutputTables out = run_dc(f);
  EXPECT_EQ(scalar(out, "cells"), 2.0);
  EXPECT_NEAR(scalar(out, "area_fraction"), 1.0, 1e-12);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(corner_volume(f, out, i), areas(out)[i], 1e-12);
  // One sphere in a sheared (triclinic) 3D cell: 6 tetrahedra fill it.
  Eigen::Matrix3d h;
  h << 1, 0.4, 0.2, 0, 1.1, -0.3, 0, 0, 0.9;
  SyntheticFrame g = make_frame(Cell(3, h, Eigen::Vector3d::Zero(), {true, true, true}),
                                Eigen::MatrixXd::Constant(3, 1, 0.5), {0.4});
  const OutputTables o3 = run_dc(g);
  EXPECT_NEAR(scalar(o3, "area_fraction"), 1.0, 1e-12);
  // A disk and a sphere of radius 2.7 at 0.25 in unit cells: the check asks for a margin of
  // 3.86 cells, so images 4 cells out on either side are copied, the most the margin allows
  // (each copy's image is kept in 4 bits a component, offset by 8: +-4 must come back as such).
  const SyntheticFrame big2 =
      make_frame(Cell::orthogonal(2, {0, 0, 0}, {1, 1, 1}, {true, true, false}),
                 Eigen::MatrixXd::Constant(2, 1, 0.25), {2.7});
  const OutputTables ob2 = run_dc(big2);
  EXPECT_GT(scalar(ob2, "margin"), 3.75);
  EXPECT_EQ(scalar(ob2, "cells"), 2.0);
  EXPECT_EQ(scalar(ob2, "copies"), 81.0);  // 9^2
  EXPECT_NEAR(scalar(ob2, "area_fraction"), 1.0, 1e-12);
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_NEAR(corner_volume(big2, ob2, i), areas(ob2)[i], 1e-12);
  const SyntheticFrame big3 =
      make_frame(Cell::orthogonal(3, {0, 0, 0}, {1, 1, 1}, {true, true, true}),
                 Eigen::MatrixXd::Constant(3, 1, 0.25), {2.7});
  const OutputTables ob3 = run_dc(big3);
  EXPECT_GT(scalar(ob3, "margin"), 3.75);
  EXPECT_EQ(scalar(ob3, "copies"), 729.0);  // 9^3: every image from -4 to 4
  EXPECT_NEAR(scalar(ob3, "area_fraction"), 1.0, 1e-12);
  for (std::size_t i = 0; i < static_cast<std::size_t>(scalar(ob3, "cells")); ++i)
    EXPECT_NEAR(corner_volume(big3, ob3, i), areas(ob3)[i], 1e-12);
}

TEST(DelaunayCellsTest, RandomPolydisperseTriclinicPackingsTileTheCell) {
  for (const int d : {2, 3}) {
    std::mt19937_64 rng(11 + d);
    std::uniform_real_distribution<double> u(0, 1);
    const int n = d == 2 ? 600 : 400;
    Eigen::Matrix3d h = Eigen::Matrix3d::Identity() * (d == 2 ? 20.0 : 8.0);
    h(0, 1) = 3.0;  // sheared
    if (d == 2) h(2, 2) = 1;
    const Cell cell(d, h, Eigen::Vector3d(5, -7, 2), {true, true, true});
    Eigen::MatrixXd x(d, n);
    std::vector<double> r(n);
    for (int k = 0; k < n; ++k) {
      Eigen::Vector3d s(u(rng), u(rng), u(rng));
      // Some particles far outside the cell: the measure must not assume wrapped input.
      s[0] += (k % 7 == 0) ? 3.0 : 0.0;
      const Eigen::Vector3d p = cell.origin() + cell.h() * s;
      for (int q = 0; q < d; ++q) x(q, k) = p[q];
      r[k] = 0.28 + 0.57 * u(rng);
    }
    const SyntheticFrame f = make_frame(cell, x, r);
    const OutputTables out = run_dc(f);
    EXPECT_NEAR(scalar(out, "area_fraction"), 1.0, 1e-10) << d;
    for (std::size_t i = 0; i < areas(out).size(); ++i)
      ASSERT_NEAR(corner_volume(f, out, i), areas(out)[i], 1e-9 * areas(out)[i] + 1e-12) << d;
    // Euler on the torus: a 2D triangulation of V vertices has exactly 2V triangles.
    if (d == 2) {
      EXPECT_EQ(scalar(out, "cells"), 2 * (scalar(out, "particles") - scalar(out, "unused")));
    }
  }
}

// A sparse 3D packing in a triclinic cell: its orthospheres are larger than the first
// margin (2 mean radii and a diameter of the largest) holds, so the margin widens and the
// new copies go into the same triangulation. Checked independently of CGAL: the cells tile
// the cell, and each is a regular (weighted Delaunay) simplex, no image of any particle
// within power distance of its orthosphere (brute force over every particle and the 5^3
// images nearest).
TEST(DelaunayCellsTest, AWidenedMarginStillGivesTheRegularTriangulation) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 40;
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity() * 10.0;
  h(0, 1) = 2.5;
  h(1, 2) = -1.5;
  const Cell cell(3, h, Eigen::Vector3d(1, 2, 3), {true, true, true});
  Eigen::MatrixXd x(3, n);
  std::vector<double> r(n);
  for (int k = 0; k < n; ++k) {
    x.col(k) = cell.origin() + h * Eigen::Vector3d(u(rng), u(rng), u(rng));
    r[k] = 0.3 + 0.4 * u(rng);
  }
  const SyntheticFrame f = make_frame(cell, x, r);
  const OutputTables out = run_dc(f);
  double rsum = 0, rmax = 0;
  for (const double v : r) rsum += v / n, rmax = std::max(rmax, v);
  EXPECT_GT(scalar(out, "margin"), (2 * rsum + 2 * rmax) / 10.0 * 1.4) << "the margin widened";
  EXPECT_NEAR(scalar(out, "area_fraction"), 1.0, 1e-10);
  const auto first = out.find("cells")->column("first").values<std::int64_t>();
  const auto part = out.find("vertices")->column("particle").values<std::int64_t>();
  const auto img = out.find("vertices")->column("image").values<std::int32_t>();
  std::size_t checked = 0;
  for (std::size_t c = 0; c < first.size(); ++c) {
    Eigen::Vector3d p[4];
    double w[4];
    for (int k = 0; k < 4; ++k) {
      const std::int64_t row = first[c] + k;
      const Eigen::Vector3i s(img[row * 3], img[row * 3 + 1], img[row * 3 + 2]);
      p[k] = x.col(part[row]) + h * s.cast<double>();
      w[k] = r[part[row]] * r[part[row]];
    }
    Eigen::Matrix3d A;
    Eigen::Vector3d b;
    for (int k = 0; k < 3; ++k) {
      A.row(k) = 2 * (p[k + 1] - p[0]).transpose();
      b[k] = (p[k + 1] - p[0]).squaredNorm() - w[k + 1] + w[0];
    }
    const Eigen::Vector3d centre = p[0] + A.fullPivLu().solve(b);
    const double r2 = (centre - p[0]).squaredNorm() - w[0];
    for (int q = 0; q < n; ++q)
      for (int i = -2; i <= 2; ++i)
        for (int j = -2; j <= 2; ++j)
          for (int k = -2; k <= 2; ++k) {
            const Eigen::Vector3d y = x.col(q) + h * Eigen::Vector3d(i, j, k);
            const double power = (y - centre).squaredNorm() - r[q] * r[q] - r2;
            ASSERT_GT(power, -1e-9 * (r2 + 1))
                << "cell " << c << " has particle " << q << " inside its orthosphere";
            ++checked;
          }
  }
  EXPECT_GT(checked, 0u);
}

TEST(DelaunayCellsTest, AttachedParticlesOnlyAndTheEmptyFrame) {
  SyntheticFrame f = hexagonal_lattice(6, 6);
  f.particles.column("radius").values<double>()[14] = 0.3;  // a rattler
  set_contacts(f, touching_pairs(f));
  const OutputTables coord = coordination(f);
  const OutputTables out = run_dc(f, true, &coord);
  EXPECT_EQ(scalar(out, "particles"), 35.0);
  EXPECT_EQ(scalar(out, "cells"), 70.0);  // 2 V on the torus
  EXPECT_NEAR(scalar(out, "area_fraction"), 1.0, 1e-12);
  const SyntheticFrame empty = make_frame(
      Cell::orthogonal(3, {0, 0, 0}, {1, 1, 1}, {true, true, true}), Eigen::MatrixXd(3, 0), {});
  const OutputTables e = run_dc(empty);
  EXPECT_EQ(scalar(e, "cells"), 0.0);
  EXPECT_EQ(e.find("vertices")->rows(), 0u);
}

TEST(DelaunayCellsTest, LaguerreCellsOfLatticesAndTheirSum) {
  // Hexagonal lattice: every power cell is the hexagon of area sqrt(3)/2; also 10^8 away from
  // the origin (orthocentres relative to a corner keep about 1e-7 there).
  OutputTables out;
  for (const double offset : {0.0, 1e8}) {
    const SyntheticFrame hex = hexagonal_lattice(6, 6, {offset, -offset});
    out = run_dc(hex);
    for (double a : out.find("particles")->column("laguerre_area").values<double>())
      ASSERT_NEAR(a, std::sqrt(3.0) / 2.0, offset == 0 ? 1e-12 : 1e-6) << "offset " << offset;
  }
  // Cubic lattice (cospherical: the tetrahedra are ambiguous, the power cells are not), and
  // the same 10^8 away from the origin, where a position's last bit is 1.5e-8: the
  // orthocentres are solved relative to a corner, so the volumes keep about 1e-7.
  for (const double offset : {0.0, 1e8}) {
    Eigen::MatrixXd x(3, 27);
    for (int k = 0; k < 27; ++k) x.col(k) << k % 3 + offset, (k / 3) % 3 - offset, k / 9 + offset;
    const Eigen::Vector3d lo(offset - 0.5, -offset - 0.5, offset - 0.5);
    const SyntheticFrame cub =
        make_frame(Cell::orthogonal(3, lo, lo + Eigen::Vector3d::Constant(3.0), {true, true, true}),
                   x, std::vector<double>(27, 0.5));
    out = run_dc(cub);
    for (double a : out.find("particles")->column("laguerre_area").values<double>())
      ASSERT_NEAR(a, 1.0, offset == 0 ? 1e-12 : 1e-6) << "offset " << offset;
  }
}

TEST(DelaunayCellsTest, LaguerreCellsOfAHandComputedPair) {
  // Two disks alternating along x in a periodic 2 x 1 cell, radii 0.6 and 0.4 at x = 0, 1:
  // the radical lines sit where |x|^2 - 0.36 = |x - 1|^2 - 0.16, i.e. x = 0.6, and by
  // symmetry at -0.6; the big disk's cell is 1.2 x 1, the small one's 0.8 x 1.
  Eigen::MatrixXd x(2, 2);
  x << 0.25, 1.25, 0.3, 0.3;
  const SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {0, 0, 0}, {2, 1, 1}, {true, true, false}), x, {0.6, 0.4});
  const OutputTables out = run_dc(f);
  const auto a = out.find("particles")->column("laguerre_area").values<double>();
  EXPECT_NEAR(a[0], 1.2, 1e-12);
  EXPECT_NEAR(a[1], 0.8, 1e-12);
}

TEST(DelaunayCellsTest, LaguerreCellsOfRandomPackingsSumToTheCell) {
  for (const int d : {2, 3}) {
    std::mt19937_64 rng(5 + d);
    std::uniform_real_distribution<double> u(0, 1);
    const int n = d == 2 ? 500 : 300;
    Eigen::Matrix3d h = Eigen::Matrix3d::Identity() * (d == 2 ? 18.0 : 7.0);
    h(0, 1) = 2.0;
    if (d == 2) h(2, 2) = 1;
    const Cell cell(d, h, Eigen::Vector3d::Zero(), {true, true, true});
    Eigen::MatrixXd x(d, n);
    std::vector<double> r(n);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d p = cell.h() * Eigen::Vector3d(u(rng), u(rng), u(rng));
      for (int q = 0; q < d; ++q) x(q, k) = p[q];
      r[k] = 0.28 + 0.57 * u(rng);
    }
    const OutputTables out = run_dc(make_frame(cell, x, r));
    double sum = 0;
    for (double a : out.find("particles")->column("laguerre_area").values<double>()) {
      ASSERT_GE(a, -1e-12) << d;  // power cells are convex, possibly empty
      sum += a;
    }
    EXPECT_NEAR(sum, cell.volume(), 1e-9 * cell.volume()) << d;
  }
}
