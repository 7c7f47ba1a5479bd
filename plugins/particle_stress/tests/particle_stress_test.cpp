// Particle stress: hand-computed cells, lattices with exact stresses, the overlap check,
// identities of random sets, and the extremes. Each case runs through the real loader.
#include <gtest/gtest.h>
#include <granpipe/testing.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "../particle_stress.hpp"

using namespace granpipe;
using namespace granpipe::testing;

namespace {

OutputTables run_stress(const SyntheticFrame& f, const std::string& lever = "contact_point",
                        const OutputTables* coord = nullptr) {
  ParamValues p;
  p.set("lever", lever);
  LoadedMeasure m("particle_stress", p);
  InputTables in;
  in.set("particles", &f.particles);
  in.set("contacts", &f.contacts);
  if (coord) in.set("coordination", coord->find("particles"));
  return m.compute(f.info, in);
}

/// The plugin with the given parameters (the readings of par, perp and align).
OutputTables run_with(const SyntheticFrame& f, const ParamValues& p) {
  LoadedMeasure m("particle_stress", p);
  InputTables in;
  in.set("particles", &f.particles);
  in.set("contacts", &f.contacts);
  return m.compute(f.info, in);
}

Eigen::Matrix2d stress2(const OutputTables& out, std::size_t k) {
  return get_tensor<2>(out.find("particles")->column("stress").values<double>(), k);
}
Eigen::Matrix2d frame_tensor(const OutputTables& out, const char* name) {
  return get_tensor<2>(out.find("scalars")->column(name).values<double>(), 0);
}
double col(const OutputTables& out, const char* name, std::size_t k) {
  return out.find("particles")->column(name).values<double>()[k];
}

/// Normal forces f = F eta on every contact of a frame (a uniform compression).
void normal_forces(SyntheticFrame& f, double F) {
  const auto x = f.particles.column("position").values<double>();
  const int d = f.info.dim;
  auto i = f.contacts.column("i").values<std::int64_t>();
  auto j = f.contacts.column("j").values<std::int64_t>();
  auto s = f.contacts.column("shift").values<std::int32_t>();
  auto force = f.contacts.column("force").values<double>();
  for (std::size_t c = 0; c < f.contacts.rows(); ++c) {
    Eigen::Vector3d l = Eigen::Vector3d::Zero();
    for (int q = 0; q < d; ++q) l[q] = x[j[c] * d + q] - x[i[c] * d + q];
    Eigen::Vector3d sh(s[c * d], s[c * d + 1], d == 3 ? s[c * d + 2] : 0);
    l += f.info.cell.h() * sh;
    if (d == 2) l[2] = 0;
    for (int q = 0; q < d; ++q) force[c * d + q] = F * l.normalized()[q];
  }
}

}  // namespace

TEST(ParticleStressTest, TwoDisksPushedApartAreInCompression) {
  // Disks of radius 1/2 at (0,0) and (1,0) in a 4 x 2 box; the first pushes the second
  // with f = (1, 0). phi = (pi/2)/8, so A = (pi/4)/phi = 4 and sigma = (1/2)(1/4) e1e1.
  Eigen::MatrixXd x(2, 2);
  x << 0, 1, 0, 0;
  SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {-1.5, -1, 0}, {2.5, 1, 1}, {false, false, false}), x, {});
  set_contacts(f, {{0, 1, {0, 0, 0}, {1, 0, 0}}});
  const OutputTables out = run_stress(f);
  Eigen::Matrix2d want;
  want << 0.125, 0, 0, 0;
  EXPECT_TRUE(stress2(out, 0).isApprox(want, 1e-15));
  EXPECT_TRUE(stress2(out, 1).isApprox(want, 1e-15));
  EXPECT_NEAR(col(out, "area", 0), 4.0, 1e-14);
  EXPECT_NEAR(col(out, "p", 0), 0.0625, 1e-15);
  EXPECT_NEAR(col(out, "q", 0), -0.0625, 1e-15);  // q = (s22 - s11)/2
  EXPECT_TRUE(frame_tensor(out, "stress").isApprox(want, 1e-15));
  EXPECT_TRUE(frame_tensor(out, "contact_stress").isApprox(want, 1e-15));
  EXPECT_NEAR(scalar(out, "check"), 0.0, 1e-15);
  EXPECT_NEAR(scalar(out, "par_mean"), 1.0, 1e-15);
  EXPECT_NEAR(scalar(out, "perp_mean"), 0.0, 1e-15);
  EXPECT_NEAR(scalar(out, "align_mean"), 1.0, 1e-15);
}

TEST(ParticleStressTest, HandComputedThreeDiskCellWithFriction) {
  // The right triangle A(0,0), B(1,0), C(0,1) (touching radii) with tangential forces.
  const double rb = std::sqrt(0.5), ra = 1.0 - rb;
  SyntheticFrame f =
      three_disk_cell(Cell::orthogonal(2, {-2, -2, 0}, {3, 3, 1}, {false, false, false}));
  const Eigen::Vector3d fab(1, 0.2, 0), fac(0.1, 2, 0), fbc(-0.25, 0.35, 0);
  set_contacts(f, {{0, 1, {0, 0, 0}, fab}, {0, 2, {0, 0, 0}, fac}, {1, 2, {0, 0, 0}, fbc}});
  const OutputTables out = run_stress(f);
  // By hand: the lever r eta and the force particle k exerts on its neighbour.
  const Eigen::Vector2d e1(1, 0), e2(0, 1), ebc = Eigen::Vector2d(-1, 1) / std::sqrt(2.0);
  const Eigen::Vector2d Fab = fab.head<2>(), Fac = fac.head<2>(), Fbc = fbc.head<2>();
  const Eigen::Matrix2d mA = ra * (e1 * Fab.transpose() + e2 * Fac.transpose());
  const Eigen::Matrix2d mB = rb * ((-e1) * (-Fab).transpose() + ebc * Fbc.transpose());
  const Eigen::Matrix2d mC = rb * ((-e2) * (-Fac).transpose() + (-ebc) * (-Fbc).transpose());
  const double V = 25.0, phi = std::numbers::pi * (ra * ra + 2 * rb * rb) / V;
  const double AA = std::numbers::pi * ra * ra / phi, AB = std::numbers::pi * rb * rb / phi;
  EXPECT_TRUE(stress2(out, 0).isApprox(mA / AA, 1e-14));
  EXPECT_TRUE(stress2(out, 1).isApprox(mB / AB, 1e-14));
  EXPECT_TRUE(stress2(out, 2).isApprox(mC / AB, 1e-14));
  const Eigen::Matrix2d sbar = (mA + mB + mC) / V;
  EXPECT_TRUE(frame_tensor(out, "stress").isApprox(sbar, 1e-14));
  // Touching exactly: sum A sigma = sum l (x) f.
  const Eigen::Matrix2d lf =
      e1 * Fab.transpose() + e2 * Fac.transpose() + std::sqrt(2.0) * ebc * Fbc.transpose();
  EXPECT_TRUE(frame_tensor(out, "contact_stress").isApprox(lf / V, 1e-14));
  EXPECT_LT(scalar(out, "check"), 1e-15);
  // Participation of B against sigma-bar, by its definition.
  const Eigen::Matrix2d sB = mB / AB;
  EXPECT_NEAR(col(out, "par", 1), (sB.array() * sbar.array()).sum() / sbar.squaredNorm(), 1e-14);
  EXPECT_NEAR(col(out, "p_par", 1), 0.5 * sB.trace() / (0.5 * sbar.trace()), 1e-14);
}

TEST(ParticleStressTest, TheReadingsOfTheAlignmentByHand) {
  // The three-disk cell with friction: B's stress is not symmetric. Each reading of
  // par / perp / align computed by hand from B's and the assembly's tensors.
  SyntheticFrame f =
      three_disk_cell(Cell::orthogonal(2, {-2, -2, 0}, {3, 3, 1}, {false, false, false}));
  set_contacts(f, {{0, 1, {0, 0, 0}, {1, 0.2, 0}},
                   {0, 2, {0, 0, 0}, {0.1, 2, 0}},
                   {1, 2, {0, 0, 0}, {-0.25, 0.35, 0}}});
  const OutputTables plain = run_stress(f);
  const Eigen::Matrix2d sB = stress2(plain, 1), sbar = frame_tensor(plain, "stress");
  ASSERT_GT(std::abs(sB(0, 1) - sB(1, 0)), 1e-3);  // the case must tell symmetric apart
  // The inner products: all four components, or the off-diagonal pair once
  // (A11 B11 + A22 B22 + (A12 B12 + A21 B21)/2).
  auto all = [](const Eigen::Matrix2d& a, const Eigen::Matrix2d& b) {
    return a(0, 0) * b(0, 0) + a(1, 1) * b(1, 1) + a(0, 1) * b(0, 1) + a(1, 0) * b(1, 0);
  };
  auto indep = [](const Eigen::Matrix2d& a, const Eigen::Matrix2d& b) {
    return a(0, 0) * b(0, 0) + a(1, 1) * b(1, 1) + 0.5 * (a(0, 1) * b(0, 1) + a(1, 0) * b(1, 0));
  };
  auto sym = [](const Eigen::Matrix2d& a) { return Eigen::Matrix2d(0.5 * (a + a.transpose())); };
  auto dev = [](const Eigen::Matrix2d& a) {
    return Eigen::Matrix2d(a - 0.5 * a.trace() * Eigen::Matrix2d::Identity());
  };
  struct Reading {
    const char* compare;
    bool symmetric;
    const char* product;
    Eigen::Matrix2d a, abar;
  };
  const Reading readings[] = {
      {"full", false, "all_components", sB, sbar},
      {"deviatoric", false, "all_components", dev(sB), dev(sbar)},
      {"full", true, "all_components", sym(sB), sym(sbar)},
      {"full", false, "independent", sB, sbar},
      {"deviatoric", true, "independent", dev(sym(sB)), dev(sym(sbar))},
  };
  for (const Reading& r : readings) {
    ParamValues p;
    p.set("compare", std::string(r.compare));
    p.set("symmetric", r.symmetric);
    p.set("inner_product", std::string(r.product));
    const OutputTables out = run_with(f, p);
    const bool ind = std::string(r.product) == "independent";
    auto dot = [&](const Eigen::Matrix2d& a, const Eigen::Matrix2d& b) {
      return ind ? indep(a, b) : all(a, b);
    };
    const double par = dot(r.a, r.abar) / dot(r.abar, r.abar);
    const Eigen::Matrix2d rest = r.a - par * r.abar;
    const double perp = std::sqrt(dot(rest, rest) / dot(r.abar, r.abar));
    const double align = dot(r.a, r.abar) / std::sqrt(dot(r.a, r.a) * dot(r.abar, r.abar));
    const std::string what =
        std::string(r.compare) + (r.symmetric ? " symmetric " : " ") + r.product;
    EXPECT_NEAR(col(out, "par", 1), par, 1e-13) << what;
    EXPECT_NEAR(col(out, "perp", 1), perp, 1e-13) << what;
    EXPECT_NEAR(col(out, "align", 1), align, 1e-13) << what;
    // The stored stress, p and q do not depend on the reading.
    EXPECT_TRUE(stress2(out, 1).isApprox(sB, 1e-15)) << what;
    EXPECT_EQ(col(out, "q_par", 1), col(plain, "q_par", 1)) << what;
  }
  // The readings differ on this cell (else the test above could not fail).
  ParamValues d;
  d.set("compare", std::string("deviatoric"));
  EXPECT_GT(std::abs(col(run_with(f, d), "align", 1) - col(plain, "align", 1)), 0.05);
}

TEST(ParticleStressTest, DeviatoricReadingOfAnIsotropicStateIsUndefined) {
  // Isotropic compression of a hexagonal lattice: s-bar = 0, so the deviatoric par, perp
  // and align are NaN (no direction to compare with), never inf; the full reading gives 1.
  SyntheticFrame f = hexagonal_lattice(6, 6);
  normal_forces(f, 2.0);
  ParamValues p;
  p.set("compare", std::string("deviatoric"));
  const OutputTables out = run_with(f, p);
  EXPECT_TRUE(std::isnan(scalar(out, "par_mean")));
  EXPECT_TRUE(std::isnan(scalar(out, "align_mean")));
  EXPECT_TRUE(std::isnan(col(out, "par", 0)));
}

TEST(ParticleStressTest, HexagonalLatticeUnderIsotropicCompression) {
  // Normal force F on six contacts: sigma^k = (r F / A) 3 I with A = sqrt(3)/2 (the area
  // per disk of the lattice, since phi = pi/(2 sqrt 3)): p = sqrt(3) F, q = 0.
  for (const double offset : {0.0, 1e8}) {
    SyntheticFrame f = hexagonal_lattice(6, 6, {offset, offset});
    normal_forces(f, 2.0);
    const OutputTables out = run_stress(f);
    for (std::size_t k = 0; k < f.particles.rows(); ++k) {
      EXPECT_NEAR(col(out, "p", k), std::sqrt(3.0) * 2.0, 1e-6) << offset;
      EXPECT_NEAR(col(out, "q", k), 0.0, 1e-6) << offset;
    }
    // The cell's edges at 1e8 keep about 8 digits of its size.
    EXPECT_NEAR(scalar(out, "solid_fraction"), std::numbers::pi / (2 * std::sqrt(3.0)),
                offset == 0.0 ? 1e-12 : 1e-8);
    EXPECT_NEAR(scalar(out, "par_mean"), 1.0, 1e-6);
    EXPECT_NEAR(scalar(out, "par_std"), 0.0, 1e-6);
    EXPECT_NEAR(scalar(out, "align_mean"), 1.0, 1e-6);
    EXPECT_NEAR(scalar(out, "check"), 0.0, 1e-6);
    // q-bar = 0: q^k || q-bar is undefined, reported NaN, never inf.
    if (offset == 0.0) {
      EXPECT_TRUE(std::isnan(col(out, "q_par", 0)));
      EXPECT_TRUE(std::isnan(scalar(out, "q_neg_frac")));
    }
  }
}

TEST(ParticleStressTest, TheCheckMeasuresTheOverlap) {
  // Spacing 1, radius 0.5005: the lever 2r exceeds the branch length by 0.001.
  SyntheticFrame f = hexagonal_lattice(4, 4);
  auto r = f.particles.column("radius").values<double>();
  for (auto& v : r) v = 0.5005;
  normal_forces(f, 1.0);
  EXPECT_NEAR(scalar(run_stress(f), "check"), 0.001, 1e-12);
  // half_branch (LAMMPS's convention) uses l/2: the sums agree exactly.
  EXPECT_LT(scalar(run_stress(f, "half_branch"), "check"), 1e-15);
}

TEST(ParticleStressTest, AreaWeightedMeanParticipationIsOneOnRandomSets) {
  // Sum_k A^k (sigma^k . sigma-bar) / |sigma-bar|^2 / Sum A^k = 1 for any forces, since
  // sigma-bar is the A-weighted mean (MEASURES.md): over all particles, rattlers included.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 400;
  Eigen::MatrixXd x(2, n);
  std::vector<double> r(n);
  for (int k = 0; k < n; ++k) {
    x.col(k) << 20 * u(rng), 20 * u(rng);
    r[k] = 0.28 + 0.57 * u(rng);
  }
  SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {0, 0, 0}, {20, 20, 1}, {true, true, false}), x, r);
  std::vector<TestContact> cs = touching_pairs(f, 0.05);
  std::normal_distribution<double> g;
  for (auto& c : cs) c.force = Eigen::Vector3d(g(rng), g(rng), 0);
  set_contacts(f, cs);
  ASSERT_GT(cs.size(), 200u);
  const OutputTables out = run_stress(f);
  double wsum = 0, asum = 0;
  for (int k = 0; k < n; ++k) {
    wsum += col(out, "area", k) * col(out, "par", k);
    asum += col(out, "area", k);
  }
  EXPECT_NEAR(wsum / asum, 1.0, 1e-12);
  EXPECT_NEAR(asum, 400.0, 1e-9);  // sum A^k = V
  // Every reading compares linear images of sigma^k and sigma-bar, so the identity holds in
  // each (the random forces make the stresses unsymmetric and deviatoric).
  for (const char* compare : {"full", "deviatoric"})
    for (const bool symmetric : {false, true})
      for (const char* product : {"all_components", "independent"}) {
        ParamValues p;
        p.set("compare", std::string(compare));
        p.set("symmetric", symmetric);
        p.set("inner_product", std::string(product));
        const OutputTables o = run_with(f, p);
        double w = 0;
        for (int k = 0; k < n; ++k) w += col(o, "area", k) * col(o, "par", k);
        EXPECT_NEAR(w / asum, 1.0, 1e-12) << compare << symmetric << product;
      }
}

TEST(ParticleStressTest, AParticleTouchingItsOwnImages) {
  // r = 1/2 in a cell 0.9 wide: one contact with the image at +x, counted on both sides.
  Eigen::MatrixXd x(2, 1);
  x << 0.2, 0.5;
  SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {0, 0, 0}, {0.9, 3, 1}, {true, false, false}), x, {0.5});
  set_contacts(f, {{0, 0, {1, 0, 0}, {1.0, 0, 0}}});
  OutputTables out = run_stress(f);
  const double V = 2.7, A = V;  // one particle: A = solid / phi = V
  EXPECT_NEAR(stress2(out, 0)(0, 0), 2 * 0.5 * 1.0 / A, 1e-15);
  EXPECT_NEAR(scalar(out, "check"), (1.0 - 0.9) / 0.9, 1e-14);
  out = run_stress(f, "half_branch");
  EXPECT_NEAR(stress2(out, 0)(0, 0), 0.9 / A, 1e-15);
}

TEST(ParticleStressTest, ThreeDimensionalSimpleCubicLattice) {
  // Six normal forces F on a unit-spaced cubic lattice: sigma = (r F / A) 2 I, A = 1: p = F.
  Eigen::MatrixXd x(3, 27);
  for (int k = 0; k < 27; ++k) x.col(k) << k % 3, (k / 3) % 3, k / 9;
  SyntheticFrame f =
      make_frame(Cell::orthogonal(3, {-0.5, -0.5, -0.5}, {2.5, 2.5, 2.5}, {true, true, true}), x,
                 std::vector<double>(27, 0.5));
  set_contacts(f, touching_pairs(f));
  normal_forces(f, 3.0);
  const OutputTables out = run_stress(f);
  EXPECT_NEAR(col(out, "area", 4), 1.0, 1e-12);
  EXPECT_NEAR(col(out, "p", 4), 3.0, 1e-12);
  EXPECT_TRUE(std::isnan(col(out, "q", 4)));  // isotropic sigma-bar: no deviator direction
  EXPECT_NEAR(scalar(out, "par_mean"), 1.0, 1e-12);
}

TEST(ParticleStressTest, EmptyFramesSingleParticlesAndRattlers) {
  SyntheticFrame empty = make_frame(Cell::orthogonal(2, {0, 0, 0}, {1, 1, 1}, {true, true, false}),
                                    Eigen::MatrixXd(2, 0), {});
  OutputTables out = run_stress(empty);
  EXPECT_EQ(out.find("particles")->rows(), 0u);
  EXPECT_TRUE(std::isnan(scalar(out, "p_bar")));
  EXPECT_TRUE(std::isnan(scalar(out, "par_mean")));
  EXPECT_EQ(scalar(out, "particles"), 0.0);
  // One particle, no contacts: zero stress; participation undefined (sigma-bar = 0).
  Eigen::MatrixXd x(2, 1);
  x << 0.5, 0.5;
  const SyntheticFrame one =
      make_frame(Cell::orthogonal(2, {0, 0, 0}, {1, 1, 1}, {true, true, false}), x, {0.1});
  out = run_stress(one);
  EXPECT_EQ(col(out, "p", 0), 0.0);
  EXPECT_TRUE(std::isnan(col(out, "par", 0)));
  EXPECT_TRUE(std::isnan(scalar(out, "check")));
  EXPECT_EQ(scalar(out, "particles"), 0.0);
}

TEST(ParticleStressTest, StatisticsFollowTheAttachedSetWhenCoordinationIsWired) {
  // A hexagonal lattice plus one rattler in a far corner of a larger, non-periodic box.
  SyntheticFrame lat = hexagonal_lattice(4, 4);
  Eigen::MatrixXd x(2, 17);
  const auto p = lat.particles.column("position").values<double>();
  for (int k = 0; k < 16; ++k) x.col(k) << p[2 * k], p[2 * k + 1];
  x.col(16) << 30, 30;
  SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {-1, -1, 0}, {40, 40, 1}, {false, false, false}), x,
                 std::vector<double>(17, 0.5));
  set_contacts(f, touching_pairs(f));
  normal_forces(f, 1.0);
  const OutputTables coord = coordination(f);
  const OutputTables with = run_stress(f, "contact_point", &coord);
  // coordination peels the lattice's boundary chains too; compare with its attached count.
  EXPECT_EQ(scalar(with, "particles"), scalar(coord, "attached"));
  EXPECT_EQ(scalar(run_stress(f), "particles"), 16.0);  // without it: particles with contacts
}

TEST(ParticleStressTest, BadHistogramRangeIsRefused) {
  ParamValues p;
  p.set("lever", std::string("contact_point"));
  p.set("area", std::string("solid_fraction"));
  p.set("compare", std::string("full"));
  p.set("symmetric", false);
  p.set("inner_product", std::string("all_components"));
  p.set("hist_lo", 1.0);
  p.set("hist_hi", 1.0);
  p.set("hist_bins", std::int64_t{10});
  EXPECT_THROW(plugins::ParticleStress{p}, InputError);
}

TEST(ParticleStressTest, LaguerreAreasFromDelaunayCells) {
  // Periodic random packing with random forces: the Laguerre cells tile the cell, so sigma-bar
  // is the same as with solid areas, while each A^k (and sigma^k) differs.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 300;
  Eigen::MatrixXd x(2, n);
  std::vector<double> r(n);
  for (int k = 0; k < n; ++k) {
    x.col(k) << 16 * u(rng), 16 * u(rng);
    r[k] = 0.28 + 0.57 * u(rng);
  }
  SyntheticFrame f =
      make_frame(Cell::orthogonal(2, {0, 0, 0}, {16, 16, 1}, {true, true, false}), x, r);
  std::vector<TestContact> cs = touching_pairs(f, 0.05);
  std::normal_distribution<double> g;
  for (auto& c : cs) c.force = Eigen::Vector3d(g(rng), g(rng), 0);
  set_contacts(f, cs);
  LoadedMeasure dc("delaunay_cells");
  InputTables din;
  din.set("particles", &f.particles);
  const OutputTables cells = dc.compute(f.info, din);
  ParamValues p;
  p.set("area", std::string("laguerre"));
  LoadedMeasure ps("particle_stress", p);
  InputTables in;
  in.set("particles", &f.particles);
  in.set("contacts", &f.contacts);
  in.set("laguerre", cells.find("particles"));
  const OutputTables lag = ps.compute(f.info, in);
  const OutputTables sol = run_stress(f);
  const auto la = cells.find("particles")->column("laguerre_area").values<double>();
  // sigma-bar = sum A sigma / sum A over particles with a cell; sum A = V. Particles hidden
  // by their overlapping neighbours' weights have no cell and drop out.
  Eigen::Matrix2d expect = Eigen::Matrix2d::Zero();
  int hidden = 0;
  for (int k = 0; k < n; ++k) {
    if (la[k] > 0) expect += stress2(sol, k) * col(sol, "area", k) / 256.0;
    hidden += !(la[k] > 0);
  }
  EXPECT_TRUE(frame_tensor(lag, "stress").isApprox(expect, 1e-10));
  EXPECT_LT(hidden, n / 10);
  for (int k = 0; k < n; ++k) {
    if (la[k] > 0) {
      ASSERT_EQ(col(lag, "area", k), la[k]);
      ASSERT_TRUE((stress2(lag, k) * la[k]).isApprox(stress2(sol, k) * col(sol, "area", k), 1e-12));
    } else {
      ASSERT_TRUE(std::isnan(col(lag, "area", k)));  // hidden: no power cell
    }
  }
  // Without the input, a clear error naming what to wire.
  InputTables missing;
  missing.set("particles", &f.particles);
  missing.set("contacts", &f.contacts);
  try {
    ps.compute(f.info, missing);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("laguerre"), std::string::npos) << e.what();
  }
}
