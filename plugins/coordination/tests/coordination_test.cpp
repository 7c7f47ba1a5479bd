// Coordination as a plain class: exact cases and extremes.
#include <gtest/gtest.h>

#include <cmath>

#include "../coordination.hpp"

using namespace granpipe;
using granpipe::plugins::Coordination;

namespace {

struct Contact {
  std::int64_t i, j;
  std::array<int, 3> shift{0, 0, 0};
};

Table particle_table(std::size_t n, int d) {
  Table t(RowKind::kParticle, n, d);
  auto id = t.add_values<std::int64_t>("id");
  for (std::size_t k = 0; k < n; ++k)
    id[k] = static_cast<std::int64_t>(100 + 3 * k);  // non-contiguous ids
  return t;
}

Table contact_table(const std::vector<Contact>& cs, int d) {
  Table t(RowKind::kContact, cs.size(), d);
  auto i = t.add_values<std::int64_t>("i");
  auto j = t.add_values<std::int64_t>("j");
  auto s = t.add_raw("shift", DType::kInt32, Shape::kVector, d).values<std::int32_t>();
  for (std::size_t k = 0; k < cs.size(); ++k) {
    i[k] = cs[k].i;
    j[k] = cs[k].j;
    for (int q = 0; q < d; ++q) s[k * d + q] = cs[k].shift[q];
  }
  return t;
}

OutputTables run(std::size_t n, const std::vector<Contact>& cs, int d,
                 std::int64_t min_contacts = 0) {
  ParamValues p;
  p.set("min_contacts", min_contacts);
  Coordination c(p);
  FrameInfo f;
  f.dim = d;
  const Table pt = particle_table(n, d), ct = contact_table(cs, d);
  InputTables in;
  in.set("particles", &pt);
  in.set("contacts", &ct);
  OutputTables out;
  c.compute(f, in, out);
  return out;
}

double scalar(const OutputTables& out, const char* name) {
  return out.find("scalars")->column(name).values<double>()[0];
}

/// Contacts of a periodic lattice by brute force over images: pairs closer than cutoff.
std::vector<Contact> lattice_contacts(const std::vector<Eigen::Vector2d>& x, double lx, double ly,
                                      double cutoff) {
  std::vector<Contact> cs;
  for (std::size_t a = 0; a < x.size(); ++a)
    for (std::size_t b = a; b < x.size(); ++b)
      for (int sx = -1; sx <= 1; ++sx)
        for (int sy = -1; sy <= 1; ++sy) {
          if (a == b && (sx < 0 || (sx == 0 && sy <= 0))) continue;  // each own-image pair once
          const Eigen::Vector2d d = x[b] + Eigen::Vector2d(sx * lx, sy * ly) - x[a];
          if (d.norm() < cutoff)
            cs.push_back({static_cast<std::int64_t>(a), static_cast<std::int64_t>(b), {sx, sy, 0}});
        }
  return cs;
}

}  // namespace

TEST(CoordinationTest, HexagonalLatticeHasSixContactsEverywhere) {
  // 6 x 6 triangular lattice, spacing 1, in a periodic 6 x 6*sqrt(3)/2 cell.
  const int nx = 6, ny = 6;
  const double lx = nx, ly = ny * std::sqrt(3.0) / 2.0;
  std::vector<Eigen::Vector2d> x;
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c < nx; ++c) x.emplace_back(c + 0.5 * (r % 2), r * std::sqrt(3.0) / 2.0);
  const auto cs = lattice_contacts(x, lx, ly, 1.0 + 1e-9);
  ASSERT_EQ(cs.size(), 3u * nx * ny);
  const auto out = run(x.size(), cs, 2);
  EXPECT_DOUBLE_EQ(scalar(out, "n_mean"), 6.0);
  EXPECT_DOUBLE_EQ(scalar(out, "n_eff_mean"), 6.0);
  EXPECT_DOUBLE_EQ(scalar(out, "n_eff_std"), 0.0);
  EXPECT_DOUBLE_EQ(scalar(out, "n_eff_cov"), 0.0);
  EXPECT_DOUBLE_EQ(scalar(out, "attached"), 36.0);
  EXPECT_DOUBLE_EQ(scalar(out, "rattlers"), 0.0);
  const Table& g = *out.find("graph");
  EXPECT_EQ(g.rows(), 2 * cs.size());
  // CSR order: sources non-decreasing, every source with 6 edges.
  const auto src = g.column("src").values<std::int64_t>();
  for (std::size_t k = 1; k < src.size(); ++k) EXPECT_LE(src[k - 1], src[k]);
  const Table& h = *out.find("histogram");
  EXPECT_EQ(h.rows(), 7u);
  EXPECT_EQ(h.column("count").values<std::int64_t>()[6], 36);
}

TEST(CoordinationTest, SquareLatticeHasFour) {
  std::vector<Eigen::Vector2d> x;
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 4; ++c) x.emplace_back(c, r);
  const auto out = run(x.size(), lattice_contacts(x, 4, 5, 1.0 + 1e-9), 2);
  EXPECT_DOUBLE_EQ(scalar(out, "n_mean"), 4.0);
  EXPECT_DOUBLE_EQ(scalar(out, "n_eff_mean"), 4.0);
  EXPECT_DOUBLE_EQ(scalar(out, "contacts"), 40.0);
}

TEST(CoordinationTest, RemovesRattlersAndDanglingChainsIteratively) {
  // Triangle 0-1-2, chain 2-3-4 hanging off it, particle 5 touches nothing.
  const std::vector<Contact> cs = {{0, 1}, {1, 2}, {2, 0}, {2, 3}, {3, 4}};
  const auto out = run(6, cs, 2);
  const auto n = out.find("particles")->column("n").values<std::int32_t>();
  const auto neff = out.find("particles")->column("n_eff").values<std::int32_t>();
  const auto att = out.find("particles")->column("attached").values<std::uint8_t>();
  EXPECT_EQ(std::vector<int>(n.begin(), n.end()), (std::vector<int>{2, 2, 3, 2, 1, 0}));
  EXPECT_EQ(std::vector<int>(att.begin(), att.end()), (std::vector<int>{1, 1, 1, 0, 0, 0}));
  EXPECT_EQ(std::vector<int>(neff.begin(), neff.end()), (std::vector<int>{2, 2, 2, 0, 0, 0}));
  EXPECT_DOUBLE_EQ(scalar(out, "n_mean"), 10.0 / 6.0);
  EXPECT_DOUBLE_EQ(scalar(out, "n_eff_mean"), 2.0);
  EXPECT_DOUBLE_EQ(scalar(out, "attached"), 3.0);
  EXPECT_DOUBLE_EQ(scalar(out, "rattlers"), 3.0);
  EXPECT_DOUBLE_EQ(scalar(out, "contacts_eff"), 3.0);
  EXPECT_EQ(out.find("graph")->rows(), 6u);
  // With min_contacts 1 only the isolated particle goes.
  const auto out1 = run(6, cs, 2, 1);
  EXPECT_DOUBLE_EQ(scalar(out1, "attached"), 5.0);
  EXPECT_DOUBLE_EQ(scalar(out1, "n_eff_mean"), 2.0);  // (2+2+3+2+1)/5
}

TEST(CoordinationTest, StdAndCovOfMixedDegrees) {
  // K4 minus one edge: degrees 3,3,2,2 -> mean 2.5, population std 0.5, cov 0.2.
  const auto out = run(4, {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}}, 2);
  EXPECT_DOUBLE_EQ(scalar(out, "n_eff_mean"), 2.5);
  EXPECT_DOUBLE_EQ(scalar(out, "n_eff_std"), 0.5);
  EXPECT_DOUBLE_EQ(scalar(out, "n_eff_cov"), 0.2);
}

TEST(CoordinationTest, ThreeDimensionalDefaultNeedsThreeContacts) {
  // A square (each particle 2 contacts) survives in 2D but not with the 3D default of 3.
  const std::vector<Contact> ring = {{0, 1}, {1, 2}, {2, 3}, {3, 0}};
  EXPECT_DOUBLE_EQ(scalar(run(4, ring, 2), "attached"), 4.0);
  EXPECT_DOUBLE_EQ(scalar(run(4, ring, 3), "attached"), 0.0);
  EXPECT_TRUE(std::isnan(scalar(run(4, ring, 3), "n_eff_mean")));
  // Tetrahedron: 3 each, survives.
  EXPECT_DOUBLE_EQ(scalar(run(4, {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}}, 3), "attached"),
                   4.0);
}

TEST(CoordinationTest, EmptyFrameGivesNaNMeansAndZeroCounts) {
  const auto out = run(0, {}, 2);
  EXPECT_TRUE(std::isnan(scalar(out, "n_mean")));
  EXPECT_TRUE(std::isnan(scalar(out, "n_eff_mean")));
  EXPECT_TRUE(std::isnan(scalar(out, "n_eff_cov")));
  EXPECT_DOUBLE_EQ(scalar(out, "attached"), 0.0);
  EXPECT_EQ(out.find("particles")->rows(), 0u);
  EXPECT_EQ(out.find("graph")->rows(), 0u);
  EXPECT_EQ(out.find("histogram")->rows(), 0u);
}

TEST(CoordinationTest, SingleParticleIsARattlerUnlessItTouchesItsOwnImages) {
  auto out = run(1, {}, 2);
  EXPECT_DOUBLE_EQ(scalar(out, "n_mean"), 0.0);
  EXPECT_DOUBLE_EQ(scalar(out, "attached"), 0.0);
  // In a cell narrower than its diameter it touches its images at +x and -x: n = 2, an
  // infinite chain through the periodic boundary, so it is attached.
  out = run(1, {{0, 0, {1, 0, 0}}}, 2);
  EXPECT_DOUBLE_EQ(scalar(out, "n_mean"), 2.0);
  EXPECT_DOUBLE_EQ(scalar(out, "attached"), 1.0);
  EXPECT_EQ(out.find("graph")->rows(), 2u);
}

TEST(CoordinationTest, DuplicateRowsCountOnceButImagesAreDistinct) {
  // (0,1) listed twice, once reversed; (0,1) through image +x is a different contact.
  const auto out = run(2, {{0, 1}, {1, 0}, {0, 1, {1, 0, 0}}, {1, 0, {-1, 0, 0}}}, 2);
  EXPECT_DOUBLE_EQ(scalar(out, "contacts"), 2.0);
  EXPECT_DOUBLE_EQ(scalar(out, "duplicates"), 2.0);
  EXPECT_DOUBLE_EQ(scalar(out, "n_eff_mean"), 2.0);
}

TEST(CoordinationTest, RejectsContactsOutsideTheFrameAndSelfContacts) {
  EXPECT_THROW(run(2, {{0, 2}}, 2), InputError);
  EXPECT_THROW(run(2, {{-1, 0}}, 2), InputError);
  EXPECT_THROW(run(2, {{1, 1}}, 2), InputError);
  ParamValues p;
  p.set("min_contacts", std::int64_t{-1});
  EXPECT_THROW(Coordination{p}, InputError);
}
