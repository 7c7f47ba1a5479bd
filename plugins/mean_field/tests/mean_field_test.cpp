// mean_field: the cell's gradient and the fit, affine and noisy fields, and unknown L-bar.
#include <gtest/gtest.h>
#include <granpipe/testing.hpp>

#include <cmath>
#include <random>

using namespace granpipe;
using namespace granpipe::testing;

namespace {

SyntheticFrame moving(const Eigen::Matrix2d& L, double noise, double offset = 0.0) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 10);
  std::normal_distribution<double> g(0, noise > 0 ? noise : 1);
  const int n = 2000;
  Eigen::MatrixXd x(2, n);
  for (int k = 0; k < n; ++k) x.col(k) << offset + u(rng), offset + u(rng);
  SyntheticFrame f = make_frame(
      Cell::orthogonal(2, {offset, offset, 0}, {offset + 10, offset + 10, 1}, {true, true, false}),
      x, {});
  auto v = f.particles.add_values<double>("velocity", Shape::kVector);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d vk =
        L * (x.col(k) - Eigen::Vector2d::Constant(offset)) + Eigen::Vector2d(0.3, -0.1);
    v[2 * k] = vk[0] + (noise > 0 ? g(rng) : 0.0);
    v[2 * k + 1] = vk[1] + (noise > 0 ? g(rng) : 0.0);
  }
  return f;
}

OutputTables run_mf(const SyntheticFrame& f) {
  LoadedMeasure m("mean_field");
  InputTables in;
  in.set("particles", &f.particles);
  return m.compute(f.info, in);
}

Eigen::Matrix2d tensor(const OutputTables& out, const char* name) {
  return get_tensor<2>(out.find("scalars")->column(name).values<double>(), 0);
}

}  // namespace

TEST(MeanFieldTest, TheCellsGradientWithItsPartsAndTheFitBeside) {
  Eigen::Matrix2d L;
  L << 0.01, 0.03, -0.01, -0.02;
  SyntheticFrame f = moving(L, 0.0, 1e8);
  Eigen::Matrix3d L3 = Eigen::Matrix3d::Zero();
  L3.topLeftCorner<2, 2>() = L;
  f.info.mean_velocity_gradient = L3;
  f.info.mean_field = MeanFieldSource::kCell;
  const OutputTables out = run_mf(f);
  EXPECT_TRUE(tensor(out, "L").isApprox(L, 1e-15));
  EXPECT_TRUE(tensor(out, "D").isApprox(0.5 * (L + L.transpose()), 1e-15));
  EXPECT_TRUE(tensor(out, "W").isApprox(0.5 * (L - L.transpose()), 1e-15));
  EXPECT_NEAR(scalar(out, "L_norm"), L.norm(), 1e-17);
  EXPECT_NEAR(scalar(out, "volumetric"), -0.01, 1e-17);
  EXPECT_EQ(scalar(out, "source"), 1.0);
  // An affine field 1e8 from the origin: the fit recovers L-bar to rounding.
  EXPECT_LT(scalar(out, "fit_residual"), 1e-6);
  EXPECT_LT(scalar(out, "fit_vs_mean_field"), 1e-6);
}

TEST(MeanFieldTest, NoisyVelocitiesGiveTheDerivedResidual) {
  // v = L x + c + noise, noise N(0, s^2) per component: the residual is ~ 2 s^2 per particle
  // against the total variance |L|^2-weighted spread of x plus 2 s^2.
  Eigen::Matrix2d L;
  L << 0.2, 0.0, 0.0, -0.2;
  const double s = 0.1;
  SyntheticFrame f = moving(L, s);
  Eigen::Matrix3d L3 = Eigen::Matrix3d::Zero();
  L3.topLeftCorner<2, 2>() = L;
  f.info.mean_velocity_gradient = L3;
  f.info.mean_field = MeanFieldSource::kCell;
  const OutputTables out = run_mf(f);
  // Var(x) = 100/12 per axis for x uniform on [0, 10]: affine variance 0.04 * 2 * 100/12.
  const double affine = 0.04 * 2 * 100.0 / 12.0, noise = 2 * s * s;
  EXPECT_NEAR(scalar(out, "fit_residual"), std::sqrt(noise / (affine + noise)), 0.01);
  EXPECT_LT(scalar(out, "fit_vs_mean_field"), 0.05);
}

TEST(MeanFieldTest, UnknownMeanFieldIsNaNAndTheFitSourceIsSaid) {
  SyntheticFrame f = moving(Eigen::Matrix2d::Identity() * 0.1, 0.0);
  OutputTables out = run_mf(f);
  EXPECT_TRUE(std::isnan(scalar(out, "L_norm")));
  EXPECT_EQ(scalar(out, "source"), 0.0);
  EXPECT_TRUE(std::isnan(scalar(out, "fit_vs_mean_field")));
  Eigen::Matrix3d L3 = Eigen::Matrix3d::Zero();
  L3(0, 0) = L3(1, 1) = 0.1;
  f.info.mean_velocity_gradient = L3;
  f.info.mean_field = MeanFieldSource::kFit;
  out = run_mf(f);
  EXPECT_EQ(scalar(out, "source"), 2.0);
  EXPECT_EQ(scalar(out, "fit_vs_mean_field"), 0.0);
  // |L-bar| = 0 (a frame at rest): norms 0, the comparison undefined, never inf.
  f.info.mean_velocity_gradient = Eigen::Matrix3d::Zero();
  f.info.mean_field = MeanFieldSource::kCell;
  out = run_mf(f);
  EXPECT_EQ(scalar(out, "L_norm"), 0.0);
  EXPECT_TRUE(std::isnan(scalar(out, "fit_vs_mean_field")));
  // No velocities and too few particles: the fit is skipped, NaN diagnostics.
  const SyntheticFrame bare =
      make_frame(Cell::orthogonal(2, {0, 0, 0}, {1, 1, 1}, {true, true, false}),
                 Eigen::MatrixXd::Zero(2, 1), {});
  out = run_mf(bare);
  EXPECT_TRUE(std::isnan(scalar(out, "fit_residual")));
}
