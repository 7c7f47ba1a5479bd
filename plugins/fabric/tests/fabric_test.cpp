// Fabric: exact lattices, a hand-computed 3-disk cell, random directions against derived
// statistics, and the extremes. Each case runs through the real plugin loader.
#include <gtest/gtest.h>
#include <granpipe/stats.hpp>
#include <granpipe/testing.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "../fabric.hpp"

using namespace granpipe;
using namespace granpipe::testing;

namespace {

OutputTables run_fabric(const SyntheticFrame& f, const Table& graph) {
  LoadedMeasure m("fabric");
  InputTables in;
  in.set("particles", &f.particles);
  in.set("graph", &graph);
  return m.compute(f.info, in);
}

OutputTables run_fabric(const SyntheticFrame& f, std::int64_t min_contacts = 0) {
  const OutputTables c = coordination(f, min_contacts);
  return run_fabric(f, *c.find("graph"));
}

Eigen::Matrix2d tensor2(const OutputTables& out, const char* port, std::size_t row) {
  return get_tensor<2>(out.find(port)->column("fabric").values<double>(), row);
}

/// A graph table from explicit directed edges (both directions must be listed).
Table graph_table(const std::vector<std::array<std::int64_t, 2>>& edges, int d) {
  Table g(RowKind::kEdge, edges.size(), d);
  auto s = g.add_values<std::int64_t>("src");
  auto t = g.add_values<std::int64_t>("dst");
  g.add_raw("shift", DType::kInt32, Shape::kVector, d);
  for (std::size_t k = 0; k < edges.size(); ++k) {
    s[k] = edges[k][0];
    t[k] = edges[k][1];
  }
  return g;
}

}  // namespace

TEST(FabricTest, HexagonalLatticeIsIsotropicEverywhere) {
  for (const double offset : {0.0, 1e8}) {
    const SyntheticFrame f = hexagonal_lattice(6, 6, {offset, -offset});
    const OutputTables out = run_fabric(f);
    for (std::size_t k = 0; k < f.particles.rows(); ++k) {
      EXPECT_TRUE(tensor2(out, "particles", k).isApprox(0.5 * Eigen::Matrix2d::Identity(), 1e-7))
          << "offset " << offset << " particle " << k;
      EXPECT_NEAR(out.find("particles")->column("alpha").values<double>()[k], 0.0, 1e-7);
    }
    EXPECT_TRUE(tensor2(out, "scalars", 0).isApprox(0.5 * Eigen::Matrix2d::Identity(), 1e-9));
    EXPECT_NEAR(scalar(out, "alpha_bar"), 0.0, 1e-9);
    EXPECT_TRUE(std::isnan(scalar(out, "direction_deg")));  // isotropic: no direction
    EXPECT_EQ(scalar(out, "contacts"), 108.0);
    EXPECT_EQ(scalar(out, "particles"), 36.0);
  }
}

TEST(FabricTest, SquareLatticeIsIsotropic) {
  // 4 x 4 unit-spaced disks, four contacts each at right angles: F^k = I/2.
  Eigen::MatrixXd x(2, 16);
  for (int k = 0; k < 16; ++k) x.col(k) << k % 4 + 0.5, k / 4 + 0.5;
  SyntheticFrame f = make_frame(Cell::orthogonal(2, {0, 0, 0}, {4, 4, 1}, {true, true, false}), x,
                                std::vector<double>(16, 0.5));
  set_contacts(f, touching_pairs(f));
  const OutputTables out = run_fabric(f);
  EXPECT_TRUE(tensor2(out, "particles", 5).isApprox(0.5 * Eigen::Matrix2d::Identity(), 1e-12));
  EXPECT_NEAR(scalar(out, "alpha_mean"), 0.0, 1e-12);
  EXPECT_EQ(scalar(out, "contacts"), 32.0);
}

TEST(FabricTest, HandComputedThreeDiskCell) {
  // A(0,0), B(1,0), C(0,1): r_A + r_B = 1, r_A + r_C = 1, r_B + r_C = sqrt(2).
  const SyntheticFrame f =
      three_disk_cell(Cell::orthogonal(2, {-5, -5, 0}, {5, 5, 1}, {false, false, false}));
  ASSERT_EQ(f.contacts.rows(), 3u);
  const OutputTables out = run_fabric(f);
  // F^A = (e1e1 + e2e2)/2; F^B = (e1e1 + (e1-e2)(e1-e2)/2)/2; F^C its mirror.
  Eigen::Matrix2d fb;
  fb << 0.75, -0.25, -0.25, 0.25;
  EXPECT_TRUE(tensor2(out, "particles", 0).isApprox(0.5 * Eigen::Matrix2d::Identity(), 1e-12));
  EXPECT_TRUE(tensor2(out, "particles", 1).isApprox(fb, 1e-12));
  const auto alpha = out.find("particles")->column("alpha").values<double>();
  EXPECT_NEAR(alpha[0], 0.0, 1e-15);
  EXPECT_NEAR(alpha[1], std::sqrt(2.0) / 4.0, 1e-15);
  EXPECT_NEAR(alpha[2], std::sqrt(2.0) / 4.0, 1e-15);
  // F-bar = (e1e1 + e2e2 + (e1-e2)(e1-e2)/2)/3 = [1/2 -1/6; -1/6 1/2], trace 1.
  Eigen::Matrix2d fbar;
  fbar << 0.5, -1.0 / 6, -1.0 / 6, 0.5;
  EXPECT_TRUE(tensor2(out, "scalars", 0).isApprox(fbar, 1e-14));
  EXPECT_NEAR(scalar(out, "alpha_bar"), 1.0 / 6.0, 1e-15);
  // alpha^k = {0, a, a}, a = sqrt(2)/4: mean 2a/3 = sqrt(2)/6, population std a sqrt(2)/3 = 1/6.
  EXPECT_NEAR(scalar(out, "alpha_mean"), std::sqrt(2.0) / 6.0, 1e-15);
  EXPECT_NEAR(scalar(out, "alpha_std"), 1.0 / 6.0, 1e-15);
  // Eigenvalues 2/3 (along (1,-1)) and 1/3: the major direction is at 135 degrees.
  const auto eig = out.find("scalars")->column("eigenvalues").values<double>();
  EXPECT_NEAR(eig[0], 2.0 / 3.0, 1e-14);
  EXPECT_NEAR(eig[1], 1.0 / 3.0, 1e-14);
  EXPECT_NEAR(scalar(out, "direction_deg"), 135.0, 1e-9);
}

TEST(FabricTest, RandomDirectionsMatchDerivedStatistics) {
  // Hubs with n = 5 leaves in uniformly random directions. A leaf (one contact) has
  // F = eta eta: alpha = 1/2 exactly in 2D, sqrt(1/3) in 3D (|eta eta - I/d|^2 = 1 - 1/d).
  // A hub has F' = (1/n) sum (eta eta - I/d) with independent zero-mean terms, so
  // E[alpha^2] = E|F'|^2 / 2 = (1 - 1/d) / (2 n): 1/20 in 2D, 1/15 in 3D.
  const int hubs = 20000, n = 5;
  for (const int d : {2, 3}) {
    std::mt19937_64 rng(42 + d);
    std::normal_distribution<double> gauss;
    Eigen::MatrixXd x = Eigen::MatrixXd::Zero(d, hubs * (n + 1));
    std::vector<std::array<std::int64_t, 2>> edges;
    for (int h = 0; h < hubs; ++h) {
      const std::int64_t hub = h * (n + 1);
      x.col(hub).setConstant(10.0 * h);
      for (int k = 1; k <= n; ++k) {
        Eigen::VectorXd u(d);
        for (int q = 0; q < d; ++q) u[q] = gauss(rng);
        x.col(hub + k) = x.col(hub) + u.normalized();
        edges.push_back({hub, hub + k});
      }
      for (int k = 1; k <= n; ++k) edges.push_back({hub + k, hub});
    }
    std::sort(edges.begin(), edges.end());
    const Eigen::Vector3d big = Eigen::Vector3d::Constant(1e7);
    const SyntheticFrame f =
        make_frame(Cell::orthogonal(d, -big, big, {false, false, false}), x, {});
    const Table g = graph_table(edges, d);
    const OutputTables out = run_fabric(f, g);
    const auto alpha = out.find("particles")->column("alpha").values<double>();
    stats::RunningStats hub2, leaf;
    for (std::size_t k = 0; k < alpha.size(); ++k)
      (k % (n + 1) == 0 ? hub2 : leaf).add(k % (n + 1) == 0 ? alpha[k] * alpha[k] : alpha[k]);
    EXPECT_NEAR(leaf.mean(), d == 2 ? 0.5 : std::sqrt(1.0 / 3.0), 1e-12) << d;
    EXPECT_NEAR(leaf.std(), 0.0, 1e-12);
    const double expect = (1.0 - 1.0 / d) / (2.0 * n);
    // The standard error of the mean of alpha^2 is below 1% of it here; allow 5 of those.
    EXPECT_NEAR(hub2.mean(), expect, 0.05 * expect) << d;
    // F-bar of 100,000 random directions: trace 1 and nearly isotropic.
    const auto fb = out.find("scalars")->column("fabric").values<double>();
    double tr = 0;
    for (int q = 0; q < d; ++q) tr += fb[q * d + q];
    EXPECT_NEAR(tr, 1.0, 1e-12);
    EXPECT_LT(scalar(out, "alpha_bar"), 0.01);
  }
}

TEST(FabricTest, SimpleCubicLatticeIn3D) {
  Eigen::MatrixXd x(3, 27);
  for (int k = 0; k < 27; ++k) x.col(k) << k % 3, (k / 3) % 3, k / 9;
  SyntheticFrame f =
      make_frame(Cell::orthogonal(3, {-0.5, -0.5, -0.5}, {2.5, 2.5, 2.5}, {true, true, true}), x,
                 std::vector<double>(27, 0.5));
  set_contacts(f, touching_pairs(f));
  const OutputTables out = run_fabric(f);
  const auto fk = out.find("particles")->column("fabric").values<double>();
  for (int q = 0; q < 9; ++q) EXPECT_NEAR(fk[13 * 9 + q], q % 4 == 0 ? 1.0 / 3.0 : 0.0, 1e-12);
  EXPECT_NEAR(scalar(out, "alpha_bar"), 0.0, 1e-12);
  EXPECT_EQ(scalar(out, "contacts"), 81.0);
}

TEST(FabricTest, CollinearContactsPointAlongTheChain) {
  // A periodic row of touching disks along x: every F^k = e1 e1, alpha = 1/2, direction 0.
  Eigen::MatrixXd x(2, 5);
  for (int k = 0; k < 5; ++k) x.col(k) << k, 0.0;
  SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {-0.5, -3, 0}, {4.5, 3, 1}, {true, false, false}), x,
                 std::vector<double>(5, 0.5));
  set_contacts(f, touching_pairs(f));
  const OutputTables out = run_fabric(f);
  EXPECT_NEAR(scalar(out, "alpha_mean"), 0.5, 1e-15);
  EXPECT_NEAR(scalar(out, "alpha_std"), 0.0, 1e-15);
  EXPECT_NEAR(scalar(out, "alpha_bar"), 0.5, 1e-15);
  EXPECT_NEAR(scalar(out, "direction_deg"), 0.0, 1e-12);
}

TEST(FabricTest, EmptyFramesAndRattlersGiveNaNNotNumbers) {
  // No particles at all.
  const SyntheticFrame empty = make_frame(
      Cell::orthogonal(2, {0, 0, 0}, {1, 1, 1}, {true, true, false}), Eigen::MatrixXd(2, 0), {});
  OutputTables out = run_fabric(empty);
  EXPECT_EQ(out.find("particles")->rows(), 0u);
  EXPECT_TRUE(std::isnan(scalar(out, "alpha_bar")));
  EXPECT_TRUE(std::isnan(scalar(out, "alpha_mean")));
  EXPECT_EQ(scalar(out, "contacts"), 0.0);
  // Three separated disks: all rattlers.
  Eigen::MatrixXd x(2, 3);
  x << 0, 3, 6, 0, 0, 0;
  const SyntheticFrame rattlers =
      make_frame(Cell::orthogonal(2, {-1, -1, 0}, {8, 2, 1}, {true, true, false}), x, {});
  out = run_fabric(rattlers);
  EXPECT_TRUE(std::isnan(out.find("particles")->column("alpha").values<double>()[1]));
  EXPECT_TRUE(std::isnan(scalar(out, "alpha_bar")));
  EXPECT_EQ(scalar(out, "particles"), 0.0);
}

TEST(FabricTest, CoincidentCentresAreAnErrorNamingTheEdge) {
  Eigen::MatrixXd x(2, 2);
  x << 1, 1, 1, 1;
  const SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {0, 0, 0}, {5, 5, 1}, {false, false, false}), x, {});
  const Table g = graph_table({{0, 1}, {1, 0}}, 2);
  try {
    run_fabric(f, g);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("graph edge 0"), std::string::npos) << e.what();
  }
}

TEST(FabricTest, TheLoadedPluginMatchesTheClass) {
  const SyntheticFrame f = hexagonal_lattice(4, 4);
  const OutputTables c = coordination(f);
  plugins::Fabric direct{ParamValues{}};
  InputTables in;
  in.set("particles", &f.particles);
  in.set("graph", c.find("graph"));
  OutputTables a;
  direct.compute(f.info, in, a);
  const OutputTables b = run_fabric(f);
  EXPECT_EQ(scalar(a, "alpha_mean"), scalar(b, "alpha_mean"));
  EXPECT_EQ(tensor2(a, "scalars", 0), tensor2(b, "scalars", 0));
}
