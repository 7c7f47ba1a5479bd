// Unit styles (unit_styles.hpp) against relations derived by hand, and convert's rescaling
// (rescale_units.hpp) on a frame with every kind of column.
#include <gtest/gtest.h>

#include <cmath>

#include "granpipe/error.hpp"
#include "granpipe_io/unit_styles.hpp"
#include "rescale_units.hpp"

using namespace granpipe;
using io::Dimension;

namespace {
const char* const kPhysical[] = {"real", "metal", "si", "cgs", "micro", "nano"};

double si(const char* style, Dimension d) {
  return io::find_unit_style(style)->si[int(d)];
}

void expect_rel(double got, double want, const std::string& what) {
  EXPECT_NEAR(got / want, 1.0, 1e-14) << what << ": " << got << " vs " << want;
}
}  // namespace

// Every style's velocity is its length over its time and its rate one over its time: a typo in
// one entry of the table breaks one of these.
TEST(UnitStyles, DerivedUnitsFollowFromLengthAndTime) {
  for (const char* s : kPhysical) {
    expect_rel(si(s, Dimension::kVelocity), si(s, Dimension::kLength) / si(s, Dimension::kTime),
               std::string(s) + " velocity");
    expect_rel(si(s, Dimension::kRate), 1.0 / si(s, Dimension::kTime), std::string(s) + " rate");
    // Torque (energy) is force times length in every LAMMPS style.
    expect_rel(si(s, Dimension::kTorque), si(s, Dimension::kForce) * si(s, Dimension::kLength),
               std::string(s) + " torque");
  }
  // In the mechanical styles force is mass length / time^2; real and metal take theirs from
  // kcal/mol and eV instead (LAMMPS converts between them with its own constants).
  for (const char* s : {"si", "cgs", "micro", "nano"})
    expect_rel(
        si(s, Dimension::kForce),
        si(s, Dimension::kMass) * si(s, Dimension::kLength) / std::pow(si(s, Dimension::kTime), 2),
        std::string(s) + " force");
}

// Hand values: 1 kcal/mol/A = 4184 J / 6.02214076e23 / 1e-10 m = 6.947695e-11 N; 1 eV/A =
// 1.602176634e-9 N; 1 g/mol = 1.66053907e-27 kg.
TEST(UnitStyles, FactorsAgainstHandValues) {
  const auto& S = io::unit_style("si", "t");
  const auto& R = io::unit_style("real", "t");
  const auto& M = io::unit_style("metal", "t");
  expect_rel(io::unit_factor(R, S, Dimension::kForce), 6.947695457055374e-11, "kcal/mol/A");
  expect_rel(io::unit_factor(M, S, Dimension::kForce), 1.602176634e-9, "eV/A");
  expect_rel(io::unit_factor(R, S, Dimension::kMass), 1.6605390671738466e-27, "g/mol");
  expect_rel(io::unit_factor(S, R, Dimension::kLength), 1e10, "m to A");
  expect_rel(io::unit_factor(S, R, Dimension::kVelocity), 1e-5, "m/s to A/fs");
  expect_rel(io::unit_factor(M, R, Dimension::kTime), 1e3, "ps to fs");
  for (const char* a : kPhysical)
    for (const char* b : kPhysical)
      for (int d = 0; d < io::kDimensions; ++d) {
        const auto& A = io::unit_style(a, "t");
        const auto& B = io::unit_style(b, "t");
        expect_rel(io::unit_factor(A, B, Dimension(d)) * io::unit_factor(B, A, Dimension(d)), 1.0,
                   std::string(a) + "<->" + b);
      }
  EXPECT_EQ(R.h5md[int(Dimension::kVelocity)], "Angstrom fs-1");
  EXPECT_TRUE(io::unit_style("lj", "t").reduced);
}

TEST(UnitStyles, UnknownStyleIsNamedWithTheChoices) {
  try {
    io::unit_style("SI", "convert --units");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("convert --units: unknown unit style 'SI'"), std::string::npos) << m;
    EXPECT_NE(m.find("lj, real, metal, si, cgs, micro, nano"), std::string::npos) << m;
  }
}

// si -> real on a 2D frame: lengths x 1e10, velocities x 1e-5, time x 1e15, rates x 1e-15,
// forces / 6.947695e-11; ids, shifts and a column of unknown dimension stay, the latter named.
TEST(RescaleUnits, EveryDimensionedNumberAndNothingElse) {
  Frame f;
  f.info.dim = 2;
  f.info.step = 7;
  f.info.time = 2e-3;
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity() * 1e-2;
  h(0, 1) = 3e-3;
  f.info.cell = Cell(2, h, Eigen::Vector3d(-5e-3, 1e-3, 0), {true, false, false});
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L(1, 1) = -0.5;
  f.info.cell_velocity_gradient = L;
  f.info.mean_velocity_gradient = L;
  f.particles = Table(RowKind::kParticle, 2, 2);
  auto id = f.particles.add_values<std::int64_t>("id");
  auto x = f.particles.add_values<double>("position", Shape::kVector);
  auto v = f.particles.add_values<double>("velocity", Shape::kVector);
  auto w = f.particles.add_values<double>("angular_velocity", Shape::kAxial);
  auto r = f.particles.add_values<double>("radius");
  auto q = f.particles.add_values<double>("c_ke");
  for (int k = 0; k < 2; ++k) {
    id[k] = 10 + k;
    x[2 * k] = 1e-3 * k, x[2 * k + 1] = 2e-3;
    v[2 * k] = 0.25, v[2 * k + 1] = -0.5;
    w[k] = 3.0;
    r[k] = 5e-4;
    q[k] = 42.0;
  }
  Table c(RowKind::kContact, 1, 2);
  c.add_values<std::int64_t>("i")[0] = 0;
  c.add_values<std::int64_t>("j")[0] = 1;
  c.add_raw("shift", DType::kInt32, Shape::kVector, 2).values<std::int32_t>()[0] = 1;
  auto cf = c.add_values<double>("force", Shape::kVector);
  cf[0] = 1.0, cf[1] = -2.0;
  f.contacts = std::move(c);

  std::set<std::string> kept;
  const Frame g = rescale_units(f, io::unit_style("si", "t"), io::unit_style("real", "t"), kept);
  EXPECT_EQ(kept, (std::set<std::string>{"particles.c_ke"}));
  EXPECT_EQ(g.info.step, 7);
  expect_rel(g.info.time, 2e12, "time");
  expect_rel(g.info.cell.h()(0, 0), 1e8, "h xx");
  expect_rel(g.info.cell.h()(0, 1), 3e7, "h xy");
  expect_rel(g.info.cell.origin()[0], -5e7, "origin");
  EXPECT_FALSE(g.info.cell.periodic(1));
  expect_rel((*g.info.cell_velocity_gradient)(1, 1), -0.5e-15, "L");
  expect_rel((*g.info.mean_velocity_gradient)(1, 1), -0.5e-15, "L-bar");
  const auto& P = g.particles;
  EXPECT_EQ(P.column("id").values<std::int64_t>()[1], 11);
  expect_rel(P.column("position").values<double>()[2], 1e7, "x");
  expect_rel(P.column("velocity").values<double>()[1], -0.5e-5, "v");
  expect_rel(P.column("angular_velocity").values<double>()[0], 3e-15, "w");
  expect_rel(P.column("radius").values<double>()[0], 5e6, "r");
  EXPECT_EQ(P.column("c_ke").values<double>()[0], 42.0);
  EXPECT_EQ(g.contacts->column("shift").values<std::int32_t>()[0], 1);
  expect_rel(g.contacts->column("force").values<double>()[1], -2.0 / 6.947695457055374e-11,
             "contact force");
}
