// Void cells: lattices, hand-made cells, dangling edges, bridges, clusters, rattlers and
// open axes. Each case runs through the real loader, with the graph from coordination.
#include <gtest/gtest.h>
#include <granpipe/testing.hpp>

#include <cmath>

using namespace granpipe;
using namespace granpipe::testing;

namespace {

struct Result {
  OutputTables coord, cells;
  double s(const char* name) const { return scalar(cells, name); }
  const Table& table(const char* port) const { return *cells.find(port); }
};

Result run_cells(const SyntheticFrame& f, std::int64_t min_contacts = 0) {
  Result r;
  r.coord = coordination(f, min_contacts);
  LoadedMeasure m("void_cells");
  InputTables in;
  in.set("particles", &f.particles);
  in.set("graph", r.coord.find("graph"));
  r.cells = m.compute(f.info, in);
  return r;
}

/// Shoelace area of cell i from its corners in `vertices` (x + h image): must equal `area`.
double corner_area(const SyntheticFrame& f, const Result& r, std::size_t i) {
  const auto first = r.table("cells").column("first").values<std::int64_t>()[i];
  const auto m = r.table("cells").column("valence").values<std::int32_t>()[i];
  const auto part = r.table("vertices").column("particle").values<std::int64_t>();
  const auto img = r.table("vertices").column("image").values<std::int32_t>();
  const auto x = f.particles.column("position").values<double>();
  const Eigen::Matrix2d h = f.info.cell.h().topLeftCorner<2, 2>();
  std::vector<Eigen::Vector2d> c;
  for (std::int64_t k = first; k < first + m; ++k)
    c.push_back(Eigen::Vector2d(x[2 * part[k]], x[2 * part[k] + 1]) +
                h * Eigen::Vector2d(img[2 * k], img[2 * k + 1]));
  double a = 0;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const Eigen::Vector2d p = c[k] - c[0], q = c[(k + 1) % c.size()] - c[0];
    a += 0.5 * (p[0] * q[1] - p[1] * q[0]);
  }
  return a;
}

SyntheticFrame disks(const Eigen::MatrixXd& x, const std::vector<double>& r, const Cell& cell) {
  SyntheticFrame f = make_frame(cell, x, r);
  set_contacts(f, touching_pairs(f, 1e-9));
  return f;
}

Cell open_box() {
  return Cell::orthogonal(2, {-10, -10, 0}, {10, 10, 1}, {false, false, false});
}

}  // namespace

TEST(VoidCellsTest, HexagonalLatticeTilesTheTorusWithTriangles) {
  for (const double offset : {0.0, 1e8}) {
    const SyntheticFrame f = hexagonal_lattice(6, 6, {offset, offset});
    const Result r = run_cells(f);
    // V - E + F = 0 on the torus: F = 108 - 36 = 72 triangles of area sqrt(3)/4.
    EXPECT_EQ(r.s("cells"), 72.0);
    EXPECT_EQ(r.s("m_mean"), 3.0);
    EXPECT_EQ(r.s("m_std"), 0.0);
    EXPECT_EQ(r.s("euler"), 0.0);
    EXPECT_EQ(r.s("outer") + r.s("wrapping") + r.s("degenerate"), 0.0);
    EXPECT_NEAR(r.s("area_fraction"), 1.0, offset == 0.0 ? 1e-12 : 1e-7);
    const auto area = r.table("cells").column("area").values<double>();
    for (std::size_t i = 0; i < area.size(); ++i) {
      ASSERT_NEAR(area[i], std::sqrt(3.0) / 4.0, 1e-7) << offset;
      ASSERT_NEAR(corner_area(f, r, i), area[i], 1e-6);
    }
  }
}

TEST(VoidCellsTest, SquareLatticeGivesUnitSquares) {
  Eigen::MatrixXd x(2, 16);
  for (int k = 0; k < 16; ++k) x.col(k) << k % 4, k / 4;
  const SyntheticFrame f =
      disks(x, std::vector<double>(16, 0.5),
            Cell::orthogonal(2, {-0.5, -0.5, 0}, {3.5, 3.5, 1}, {true, true, false}));
  const Result r = run_cells(f);
  EXPECT_EQ(r.s("cells"), 16.0);
  EXPECT_EQ(r.s("m_mean"), 4.0);
  EXPECT_NEAR(r.s("area_sum"), 16.0, 1e-12);
  const auto hist = r.table("histogram").column("count").values<std::int64_t>();
  ASSERT_EQ(hist.size(), 5u);
  EXPECT_EQ(hist[4], 16);
}

TEST(VoidCellsTest, HandComputedThreeDiskCell) {
  const SyntheticFrame f = three_disk_cell(open_box());
  const Result r = run_cells(f);
  EXPECT_EQ(r.s("cells"), 1.0);
  EXPECT_EQ(r.s("outer"), 1.0);  // the outside of the triangle, walked clockwise
  EXPECT_NEAR(r.table("cells").column("area").values<double>()[0], 0.5, 1e-15);
  const auto c = r.table("cells").column("centroid").values<double>();
  EXPECT_NEAR(c[0], 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(c[1], 1.0 / 3.0, 1e-15);
  // Corners counter-clockwise: A, B, C in some rotation.
  const auto part = r.table("vertices").column("particle").values<std::int64_t>();
  ASSERT_EQ(part.size(), 3u);
  EXPECT_EQ((part[1] - part[0] + 3) % 3, 1);
}

TEST(VoidCellsTest, FourDiskCellWithADanglingEdgeInsideCountsItTwice) {
  // A unit square of disks (r = 1/2) and a small disk inside touching only the corner at
  // the origin. With min_contacts 1 the spur stays: the cell's walk goes out and back along
  // it, valence 4 + 2 = 6, area 1.
  Eigen::MatrixXd x(2, 5);
  x << 0, 1, 1, 0, 0.45, 0, 0, 1, 1, 0.45;
  const double re = std::sqrt(2 * 0.45 * 0.45) - 0.5;
  const SyntheticFrame f = disks(x, {0.5, 0.5, 0.5, 0.5, re}, open_box());
  ASSERT_EQ(f.contacts.rows(), 5u);
  Result r = run_cells(f, 1);
  ASSERT_EQ(r.s("cells"), 1.0);
  EXPECT_EQ(r.table("cells").column("valence").values<std::int32_t>()[0], 6);
  EXPECT_NEAR(r.table("cells").column("area").values<double>()[0], 1.0, 1e-15);
  const auto c = r.table("cells").column("centroid").values<double>();
  EXPECT_NEAR(c[0], 0.5, 1e-15);
  EXPECT_NEAR(c[1], 0.5, 1e-15);
  // With the default min_contacts (2) the spur is peeled off: a plain square.
  r = run_cells(f);
  EXPECT_EQ(r.table("cells").column("valence").values<std::int32_t>()[0], 4);
}

TEST(VoidCellsTest, TwoTrianglesJoinedByABridge) {
  // Triangles (0,1,2) and (3,4,5) of unit disks, joined by the edge 2-3.
  const double s = std::sqrt(3.0) / 2.0;
  Eigen::MatrixXd x(2, 6);
  x << 0, 1, 0.5 + s, 1.5 + s, 2.5 + s, 2 + s, 0, 0, 0.5, 0.5, 0.5, 0.5;
  // Place them by hand: triangle A = (0,0), (1,0), (0.5, s); B mirrored to the right.
  x.col(0) << 0, 0;
  x.col(1) << 0, 1;
  x.col(2) << s, 0.5;
  x.col(3) << s + 1, 0.5;
  x.col(4) << 2 * s + 1, 0;
  x.col(5) << 2 * s + 1, 1;
  const SyntheticFrame f = disks(x, std::vector<double>(6, 0.5), open_box());
  ASSERT_EQ(f.contacts.rows(), 7u);
  const Result r = run_cells(f, 1);
  EXPECT_EQ(r.s("cells"), 2.0);
  EXPECT_EQ(r.s("outer"), 1.0);  // one outer walk, over the bridge both ways
  EXPECT_EQ(r.s("faces"), 3.0);
  EXPECT_NEAR(r.s("area_sum"), 2 * std::sqrt(3.0) / 4.0, 1e-12);
}

TEST(VoidCellsTest, SeparateClustersInAPeriodicCell) {
  Eigen::MatrixXd x(2, 6);
  const double s = std::sqrt(3.0) / 2.0;
  x << 1, 2, 1.5, 6, 7, 6.5, 1, 1, 1 + s, 5, 5, 5 + s;
  const SyntheticFrame f = disks(x, std::vector<double>(6, 0.5),
                                 Cell::orthogonal(2, {0, 0, 0}, {10, 10, 1}, {true, true, false}));
  const Result r = run_cells(f);
  EXPECT_EQ(r.s("cells"), 2.0);
  EXPECT_EQ(r.s("outer"), 2.0);
  EXPECT_EQ(r.s("m_mean"), 3.0);
}

TEST(VoidCellsTest, ARattlerRemovedByCoordinationOpensAHexagon) {
  // Shrink one lattice disk so that it touches nobody: its six triangles become one cell
  // of valence 6 and area 6 sqrt(3)/4.
  SyntheticFrame f = hexagonal_lattice(6, 6);
  f.particles.column("radius").values<double>()[14] = 0.3;
  set_contacts(f, touching_pairs(f));
  const Result r = run_cells(f);
  EXPECT_EQ(r.s("cells"), 72.0 - 6.0 + 1.0);
  EXPECT_NEAR(r.s("area_fraction"), 1.0, 1e-12);
  const auto val = r.table("cells").column("valence").values<std::int32_t>();
  const auto area = r.table("cells").column("area").values<double>();
  int hexagons = 0;
  for (std::size_t i = 0; i < val.size(); ++i)
    if (val[i] == 6) {
      ++hexagons;
      EXPECT_NEAR(area[i], 6 * std::sqrt(3.0) / 4.0, 1e-12);
      EXPECT_NEAR(corner_area(f, r, i), area[i], 1e-12);
    }
  EXPECT_EQ(hexagons, 1);
  EXPECT_EQ(r.s("euler"), 0.0);
}

TEST(VoidCellsTest, AnOpenAxisLeavesTheBoundaryFacesOut) {
  // Three rows of a hexagonal lattice, periodic along x only: 2 x 12 triangles between the
  // rows; the faces below and above the strip wrap the x axis and are left out.
  const int nx = 6;
  const double s = std::sqrt(3.0) / 2.0;
  Eigen::MatrixXd x(2, 3 * nx);
  for (int b = 0; b < 3; ++b)
    for (int a = 0; a < nx; ++a) x.col(b * nx + a) << a + 0.5 * (b % 2), b * s;
  const SyntheticFrame f =
      disks(x, std::vector<double>(3 * nx, 0.5),
            Cell::orthogonal(2, {0, -5, 0}, {double(nx), 5, 1}, {true, false, false}));
  const Result r = run_cells(f, 1);
  EXPECT_EQ(r.s("cells"), 24.0);
  EXPECT_EQ(r.s("wrapping"), 2.0);
  EXPECT_EQ(r.s("m_mean"), 3.0);
}

TEST(VoidCellsTest, EmptyFramesAndThreeDimensionsAreHandled) {
  const SyntheticFrame empty = make_frame(
      Cell::orthogonal(2, {0, 0, 0}, {1, 1, 1}, {true, true, false}), Eigen::MatrixXd(2, 0), {});
  const Result r = run_cells(empty);
  EXPECT_EQ(r.s("cells"), 0.0);
  EXPECT_TRUE(std::isnan(r.s("m_mean")));
  EXPECT_EQ(r.table("histogram").rows(), 0u);
  // A frame of rattlers only: no graph, no cells.
  Eigen::MatrixXd x(2, 2);
  x << 1, 5, 1, 5;
  const Result rr = run_cells(disks(x, {0.5, 0.5}, open_box()));
  EXPECT_EQ(rr.s("cells"), 0.0);
  EXPECT_EQ(rr.s("faces"), 0.0);
  // 3D: a clear error pointing at delaunay_cells.
  SyntheticFrame f3 = make_frame(Cell::orthogonal(3, {0, 0, 0}, {1, 1, 1}, {true, true, true}),
                                 Eigen::MatrixXd::Zero(3, 1), {0.1});
  try {
    run_cells(f3);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("delaunay_cells"), std::string::npos) << e.what();
  }
}
