// Rotation: rigid spin against the mean field's own spin, derived statistics of random
// spins, the sign filter, and |L-bar| = 0. Each case runs through the real loader.
#include <gtest/gtest.h>
#include <granpipe/testing.hpp>

#include <cmath>
#include <numbers>
#include <random>

using namespace granpipe;
using namespace granpipe::testing;

namespace {

SyntheticFrame spinning(const std::vector<double>& w, int d = 2) {
  const auto n = static_cast<Eigen::Index>(w.size() / (d == 2 ? 1 : 3));
  SyntheticFrame f = make_frame(Cell::orthogonal(d, {0, 0, 0}, {10, 10, 10}, {true, true, true}),
                                Eigen::MatrixXd::Zero(d, n), {});
  auto col = f.particles.add_values<double>("angular_velocity", Shape::kAxial);
  std::copy(w.begin(), w.end(), col.begin());
  return f;
}

OutputTables run_rotation(const SyntheticFrame& f, const std::string& sign = "all",
                          std::int64_t axis = 3, const Table* coord = nullptr) {
  ParamValues p;
  p.set("sign", sign);
  p.set("axis", axis);
  LoadedMeasure m("rotation", p);
  InputTables in;
  in.set("particles", &f.particles);
  if (coord) in.set("coordination", coord);
  return m.compute(f.info, in);
}

}  // namespace

TEST(RotationTest, RigidSpinEqualsTheMeanFieldSpin) {
  // L = [0 -W; W 0]: |L| = sqrt(2) W and the continuum spins at W. Particles spinning with
  // it have omega/|L| = 1/sqrt(2) = spin_bar.
  const double W = 0.37;
  SyntheticFrame f = spinning(std::vector<double>(50, W));
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L(0, 1) = -W;
  L(1, 0) = W;
  f.info.mean_velocity_gradient = L;
  const OutputTables out = run_rotation(f);
  EXPECT_NEAR(scalar(out, "L_norm"), std::sqrt(2.0) * W, 1e-15);
  EXPECT_NEAR(scalar(out, "spin_bar"), 1.0 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(scalar(out, "omega_mean"), scalar(out, "spin_bar"), 1e-15);
  EXPECT_NEAR(scalar(out, "omega_std"), 0.0, 1e-15);
  EXPECT_EQ(scalar(out, "ccw_frac"), 1.0);
  EXPECT_NEAR(out.find("particles")->column("omega_norm").values<double>()[7], 1.0 / std::sqrt(2.0),
              1e-15);
}

TEST(RotationTest, RandomSpinsMatchDerivedStatistics) {
  // omega ~ N(0, s^2): Std = s, E|omega| = s sqrt(2/pi), the 90% quantile of |omega| is
  // s z_0.95 = 1.6448536 s, and half spin each way.
  const double s = 2.5, lnorm = 0.5;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, s);
  std::vector<double> w(200000);
  for (auto& v : w) v = g(rng);
  SyntheticFrame f = spinning(w);
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L(0, 0) = lnorm;  // |L| = 0.5, no spin
  f.info.mean_velocity_gradient = L;
  const OutputTables out = run_rotation(f, "ccw");
  const double n = static_cast<double>(w.size());
  // Tolerances: 5 standard errors of each estimate.
  EXPECT_NEAR(scalar(out, "omega_mean"), 0.0, 5 * s / std::sqrt(n) / lnorm);
  EXPECT_NEAR(scalar(out, "omega_std"), s / lnorm, 5 * s / std::sqrt(2 * n) / lnorm);
  EXPECT_NEAR(scalar(out, "abs_mean"), s * std::sqrt(2 / std::numbers::pi) / lnorm,
              5 * s / std::sqrt(n) / lnorm);
  EXPECT_NEAR(scalar(out, "abs_q90"), 1.6448536 * s / lnorm, 0.02 * s / lnorm);
  EXPECT_NEAR(scalar(out, "ccw_frac"), 0.5, 5 * 0.5 / std::sqrt(n));
  EXPECT_EQ(scalar(out, "spin_bar"), 0.0);
  // The filter keeps exactly the counter-clockwise ones.
  const auto shown = out.find("particles")->column("shown").values<std::uint8_t>();
  std::int64_t kept = 0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    ASSERT_EQ(shown[k], w[k] > 0 ? 1 : 0);
    kept += shown[k];
  }
  EXPECT_EQ(scalar(out, "shown"), static_cast<double>(kept));
  EXPECT_EQ(scalar(run_rotation(f, "cw"), "shown"), n - static_cast<double>(kept));
}

TEST(RotationTest, AFrameAtRestOrWithoutAMeanFieldGivesNaNNotInf) {
  SyntheticFrame f = spinning({1.0, -2.0, 3.0});
  OutputTables out = run_rotation(f);  // no mean field at all
  EXPECT_TRUE(std::isnan(scalar(out, "L_norm")));
  EXPECT_TRUE(std::isnan(scalar(out, "omega_mean")));
  EXPECT_TRUE(std::isnan(out.find("particles")->column("omega_norm").values<double>()[0]));
  EXPECT_NEAR(scalar(out, "raw_mean"), 2.0 / 3.0, 1e-15);   // the raw statistics remain
  f.info.mean_velocity_gradient = Eigen::Matrix3d::Zero();  // |L-bar| = 0
  out = run_rotation(f);
  EXPECT_EQ(scalar(out, "L_norm"), 0.0);
  EXPECT_TRUE(std::isnan(scalar(out, "abs_mean")));
  EXPECT_FALSE(std::isinf(scalar(out, "abs_mean")));
}

TEST(RotationTest, ThreeDimensionalAxialVectors) {
  // Two spheres spinning about x and -z; the signed component follows `axis`.
  SyntheticFrame f = spinning({2, 0, 0, 0, 0, -1}, 3);
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L(2, 1) = 1.0;  // dv_z/dy: |L| = 1, spin about x of 1/2
  f.info.mean_velocity_gradient = L;
  OutputTables out = run_rotation(f, "ccw", 1);
  EXPECT_NEAR(scalar(out, "spin_bar"), 0.5, 1e-15);
  EXPECT_EQ(scalar(out, "shown"), 1.0);
  EXPECT_EQ(scalar(out, "omega_mean"), 1.0);  // (2 + 0)/2
  const auto mag = out.find("particles")->column("magnitude").values<double>();
  EXPECT_EQ(mag[0], 2.0);
  EXPECT_EQ(mag[1], 1.0);
  out = run_rotation(f, "cw", 3);
  EXPECT_EQ(scalar(out, "shown"), 1.0);
  EXPECT_EQ(scalar(out, "spin_bar"), 0.0);
}

TEST(RotationTest, TheAttachedSetAndTheEmptyFrame) {
  SyntheticFrame f = spinning({1, 1, -5});
  f.info.mean_velocity_gradient = Eigen::Matrix3d::Identity();
  Table coord(RowKind::kParticle, 3, 2);
  auto a = coord.add_values<std::uint8_t>("attached");
  a[0] = a[1] = 1;  // the third is a rattler, spinning fast as rattlers do
  const OutputTables out = run_rotation(f, "all", 3, &coord);
  EXPECT_EQ(scalar(out, "particles"), 2.0);
  EXPECT_NEAR(scalar(out, "omega_mean"), 1.0 / std::sqrt(2.0), 1e-15);
  EXPECT_EQ(out.find("particles")->column("shown").values<std::uint8_t>()[2], 0);
  const OutputTables empty = run_rotation(spinning({}));
  EXPECT_EQ(scalar(empty, "particles"), 0.0);
  EXPECT_TRUE(std::isnan(scalar(empty, "raw_mean")));
  EXPECT_TRUE(std::isnan(scalar(empty, "ccw_frac")));
}
