// cell_gradient: affine fields (every L^i = L-bar) on void cells and space cells, in 2D,
// 3D and sheared cells; the area-weighted mean under non-affine motion; degenerate cells;
// the ranked shares and the microband filter. Each case runs through the real loader.
#include <gtest/gtest.h>
#include <granpipe/testing.hpp>

#include <cmath>
#include <random>

using namespace granpipe;
using namespace granpipe::testing;

namespace {

void set_velocity(SyntheticFrame& f, const Eigen::MatrixXd& L, double noise = 0.0,
                  unsigned seed = 1) {
  const int d = f.info.dim;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, noise > 0 ? noise : 1);
  const auto x = f.particles.column("position").values<double>();
  auto v = f.particles.add_values<double>("velocity", Shape::kVector);
  for (std::size_t k = 0; k < f.particles.rows(); ++k) {
    const Eigen::VectorXd vk = L * Eigen::Map<const Eigen::VectorXd>(x.data() + k * d, d);
    for (int q = 0; q < d; ++q) v[k * d + q] = vk[q] + (noise > 0 ? g(rng) : 0.0);
  }
  Eigen::Matrix3d L3 = Eigen::Matrix3d::Zero();
  L3.topLeftCorner(d, d) = L;
  f.info.mean_velocity_gradient = L3;
  f.info.mean_field = MeanFieldSource::kCell;
}

OutputTables cells_of(const SyntheticFrame& f, const std::string& plugin) {
  LoadedMeasure m(plugin);
  InputTables in;
  in.set("particles", &f.particles);
  OutputTables coord;
  if (plugin == "void_cells") {
    coord = coordination(f);
    in.set("graph", coord.find("graph"));
  }
  return m.compute(f.info, in);
}

OutputTables gradient(const SyntheticFrame& f, const OutputTables& cells,
                      const std::string& filter = "right") {
  ParamValues p;
  p.set("filter", filter);
  LoadedMeasure m("cell_gradient", p);
  InputTables in;
  in.set("particles", &f.particles);
  in.set("cells", cells.find("cells"));
  in.set("vertices", cells.find("vertices"));
  return m.compute(f.info, in);
}

double col(const OutputTables& out, const char* name, std::size_t i) {
  return out.find("cells")->column(name).values<double>()[i];
}

Eigen::Matrix2d L2() {
  Eigen::Matrix2d L;
  L << 0.01, 0.025, -0.007, -0.02;
  return L;
}

SyntheticFrame random_packing(int d, int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity() * (d == 2 ? 14.0 : 6.0);
  h(0, 1) = 1.5;
  if (d == 2) h(2, 2) = 1;
  const Cell cell(d, h, Eigen::Vector3d(-3, 2, 1), {true, true, true});
  Eigen::MatrixXd x(d, n);
  std::vector<double> r(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d p = cell.origin() + cell.h() * Eigen::Vector3d(u(rng), u(rng), u(rng));
    for (int q = 0; q < d; ++q) x(q, k) = p[q];
    r[k] = 0.3 + 0.5 * u(rng);
  }
  SyntheticFrame f = make_frame(cell, x, r);
  set_contacts(f, touching_pairs(f, 0.15));
  return f;
}

/// A hexagonal lattice with jittered sites and every seventh disk shrunk to a rattler: a
/// planar contact graph with triangles, and larger cells where the rattlers were.
SyntheticFrame jittered_lattice(unsigned seed) {
  SyntheticFrame f = hexagonal_lattice(12, 12);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.02, 0.02);
  auto x = f.particles.column("position").values<double>();
  auto r = f.particles.column("radius").values<double>();
  for (auto& c : x) c += u(rng);
  for (std::size_t k = 0; k < r.size(); k += 7) r[k] = 0.2;
  set_contacts(f, touching_pairs(f, 0.06));
  return f;
}

}  // namespace

TEST(CellGradientTest, AffineMotionGivesLBarInEveryVoidCell) {
  for (const double offset : {0.0, 1e8}) {
    SyntheticFrame f = hexagonal_lattice(6, 6, {offset, offset});
    set_velocity(f, L2());
    const OutputTables c = cells_of(f, "void_cells");
    const OutputTables out = gradient(f, c);
    const auto Lc = out.find("cells")->column("L").values<double>();
    for (std::size_t i = 0; i < out.find("cells")->rows(); ++i)
      ASSERT_TRUE(get_tensor<2>(Lc, i).isApprox(L2(), offset == 0 ? 1e-12 : 1e-5))
          << offset << " cell " << i;
    EXPECT_NEAR(scalar(out, "par_mean"), 1.0, offset == 0 ? 1e-12 : 1e-5);
    EXPECT_NEAR(scalar(out, "perp_mean"), 0.0, offset == 0 ? 1e-12 : 1e-5);
    EXPECT_EQ(scalar(out, "neg_frac"), 0.0);
    // Equal cells, equal participation: each ranked bin's share is its share of the cells
    // (72 cells in 20 bins: 3 or 4 each).
    EXPECT_NEAR(scalar(out, "top10_over_bottom10"), 1.0, 1e-5);
    EXPECT_NEAR(scalar(out, "top10_over_mean"), 1.0, 1e-5);
    EXPECT_NEAR(scalar(out, "bottom10_over_mean"), 1.0, 1e-5);
    const auto share = out.find("ranked")->column("share").values<double>();
    const auto count = out.find("ranked")->column("cells").values<std::int64_t>();
    for (std::size_t b = 0; b < share.size(); ++b) EXPECT_NEAR(share[b], count[b] / 72.0, 1e-5);
  }
}

TEST(CellGradientTest, AffineMotionOnSpaceCellsIn2DAnd3DShearedCells) {
  for (const int d : {2, 3}) {
    SyntheticFrame f = random_packing(d, d == 2 ? 200 : 150, 3);
    Eigen::MatrixXd L = Eigen::MatrixXd::Zero(d, d);
    L(0, 0) = 0.01;
    L(0, 1) = 0.03;
    L(1, 1) = -0.02;
    if (d == 3) L(2, 0) = 0.005;
    set_velocity(f, L);
    const OutputTables c = cells_of(f, "delaunay_cells");
    const OutputTables out = gradient(f, c);
    EXPECT_NEAR(scalar(out, "par_mean"), 1.0, 1e-9) << d;
    EXPECT_NEAR(scalar(out, "perp_mean"), 0.0, 1e-9) << d;
    EXPECT_NEAR(scalar(out, "area_mean_error"), 0.0, 1e-9) << d;
  }
}

TEST(CellGradientTest, AreaWeightedMeanIsLBarUnderNonAffineMotion) {
  // Internal edges cancel between neighbouring cells; what remains at the periodic
  // boundary is the mean field's image velocity: sum A^i L^i = V L-bar, whatever the noise.
  for (const std::string plugin : {"void_cells", "delaunay_cells"}) {
    SyntheticFrame f = jittered_lattice(5);
    set_velocity(f, L2(), 0.05, 9);
    const OutputTables c = cells_of(f, plugin);
    const OutputTables out = gradient(f, c);
    if (plugin == "void_cells") {
      ASSERT_NEAR(scalar(c, "area_fraction"), 1.0, 1e-9) << "the cells must tile the cell";
    }
    EXPECT_NEAR(scalar(out, "area_mean_error"), 0.0, 1e-9) << plugin;
    EXPECT_GT(scalar(out, "perp_mean"), 0.1) << plugin;  // the noise is there
    // The decile ratio is the quotient of its two well-conditioned parts.
    EXPECT_NEAR(scalar(out, "top10_over_bottom10"),
                scalar(out, "top10_over_mean") / scalar(out, "bottom10_over_mean"), 1e-12)
        << plugin;
    EXPECT_GT(scalar(out, "top10_over_mean"), 1.0) << plugin;
    EXPECT_LT(scalar(out, "bottom10_over_mean"), 1.0) << plugin;
  }
  SyntheticFrame f3 = random_packing(3, 150, 6);
  Eigen::MatrixXd L = Eigen::MatrixXd::Identity(3, 3) * 0.01;
  L(0, 2) = 0.02;
  set_velocity(f3, L, 0.05, 4);
  const OutputTables out3 = gradient(f3, cells_of(f3, "delaunay_cells"));
  EXPECT_NEAR(scalar(out3, "area_mean_error"), 0.0, 1e-9);
}

TEST(CellGradientTest, DegenerateCellsAreFlaggedNotBlownUp) {
  // Hand-made cells: a proper triangle and one with three collinear corners.
  Eigen::MatrixXd x(2, 4);
  x << 0, 1, 0, 2, 0, 0, 1, 0;
  SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {-5, -5, 0}, {5, 5, 1}, {false, false, false}), x, {});
  set_velocity(f, L2(), 0.1);
  OutputTables cells;
  Table ct(RowKind::kCell, 2, 2);
  auto val = ct.add_values<std::int32_t>("valence");
  auto first = ct.add_values<std::int64_t>("first");
  val[0] = val[1] = 3;
  first[0] = 0;
  first[1] = 3;
  Table vt(RowKind::kVertex, 6, 2);
  auto part = vt.add_values<std::int64_t>("particle");
  vt.add_raw("image", DType::kInt32, Shape::kVector, 2);
  const std::int64_t corners[] = {0, 1, 2, 0, 1, 3};
  for (int k = 0; k < 6; ++k) part[k] = corners[k];
  cells.set("cells", std::move(ct));
  cells.set("vertices", std::move(vt));
  const OutputTables out = gradient(f, cells);
  EXPECT_EQ(out.find("cells")->column("degenerate").values<std::uint8_t>()[1], 1);
  EXPECT_TRUE(std::isnan(col(out, "par", 1)));
  EXPECT_FALSE(std::isinf(col(out, "filter", 1)));
  EXPECT_EQ(scalar(out, "cells"), 1.0);
  EXPECT_EQ(scalar(out, "degenerate"), 1.0);
  // The hand-computed triangle: L = W E^-1 with its three corner velocities.
  const auto v = f.particles.column("velocity").values<double>();
  Eigen::Matrix2d E, W;
  E << 1, 0, 0, 1;
  W << v[2] - v[0], v[4] - v[0], v[3] - v[1], v[5] - v[1];
  const Eigen::Matrix2d want = W * E.inverse();
  EXPECT_TRUE(
      get_tensor<2>(out.find("cells")->column("L").values<double>(), 0).isApprox(want, 1e-14));
}

TEST(CellGradientTest, MicrobandFilterAndAZeroMeanField) {
  // L-bar = Phi itself: every cell's filter is |Phi|^2; against the left filter
  // Phi_right . Phi_left = 0.49^2 - 0.41^2 - 0.58^2 + 0.49^2.
  Eigen::Matrix2d phi;
  phi << 0.49, 0.41, -0.58, -0.49;
  SyntheticFrame f = hexagonal_lattice(4, 4);
  set_velocity(f, phi);
  const OutputTables c = cells_of(f, "void_cells");
  EXPECT_NEAR(col(gradient(f, c), "filter", 0), phi.squaredNorm(), 1e-12);
  EXPECT_NEAR(col(gradient(f, c, "left"), "filter", 0),
              0.49 * 0.49 - 0.41 * 0.41 - 0.58 * 0.58 + 0.49 * 0.49, 1e-12);
  // A frame at rest: participation undefined, the normalised filter too; no inf anywhere.
  set_velocity(f, Eigen::Matrix2d::Zero());
  const OutputTables rest = gradient(f, c);
  EXPECT_TRUE(std::isnan(scalar(rest, "par_mean")));
  EXPECT_TRUE(std::isnan(col(rest, "filter_norm", 0)));
  EXPECT_TRUE(std::isnan(scalar(rest, "area_mean_error")));
}
