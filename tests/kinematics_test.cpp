// Rates and the mean field (io/kinematics): exact cases and extremes.
#include <gtest/gtest.h>

#include "granpipe/velocity_fit.hpp"

#include <random>

#include "fit_sums_avx512.hpp"
#include "granpipe_io/kinematics.hpp"

using namespace granpipe;

namespace {

std::optional<Eigen::Matrix3d> fit_L(const Table& t, int d) {
  if (auto f = fit_velocity_gradient(t, d)) return f->L;
  return std::nullopt;
}

Table particles(const std::vector<Eigen::Vector2d>& x, const std::vector<Eigen::Vector2d>& v,
                std::int64_t first_id = 1) {
  Table t(RowKind::kParticle, x.size(), 2);
  auto id = t.add_values<std::int64_t>(particle_col::kId);
  auto xs = t.add_values<double>(particle_col::kPosition, Shape::kVector);
  for (std::size_t r = 0; r < x.size(); ++r) {
    id[r] = first_id + static_cast<std::int64_t>(r);
    xs[2 * r] = x[r][0];
    xs[2 * r + 1] = x[r][1];
  }
  if (!v.empty()) {
    auto vs = t.add_values<double>(particle_col::kVelocity, Shape::kVector);
    for (std::size_t r = 0; r < v.size(); ++r) {
      vs[2 * r] = v[r][0];
      vs[2 * r + 1] = v[r][1];
    }
  }
  return t;
}

Cell box2(double lx, double ly, double xy = 0, Eigen::Vector2d o = {0, 0}) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  h(0, 0) = lx;
  h(1, 1) = ly;
  h(0, 1) = xy;
  return Cell(2, h, Eigen::Vector3d(o[0], o[1], 0), {true, true, true});
}

}  // namespace

// An exact affine field v = A x + c is recovered exactly, even 1e8 away from the origin.
TEST(Kinematics, FitRecoversAnAffineFieldExactly) {
  Eigen::Matrix2d A;
  A << -0.01, 0.3, 0.02, 0.005;
  const Eigen::Vector2d c(0.7, -0.2);
  for (double offset : {0.0, 1e8}) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0, 50);
    std::vector<Eigen::Vector2d> x, v;
    for (int k = 0; k < 500; ++k) {
      x.emplace_back(offset + u(rng), offset + u(rng));
      v.push_back(A * x.back() + c);
    }
    const auto L = fit_L(particles(x, v), 2);
    ASSERT_TRUE(L);
    const double tol = offset == 0 ? 1e-14 : 1e-6;  // c + A x itself has 1e-16 x 1e8 rounding
    EXPECT_LT((L->topLeftCorner(2, 2) - A).cwiseAbs().maxCoeff(), tol) << *L;
    EXPECT_EQ(L->row(2).norm() + L->col(2).norm(), 0.0);
  }
}

// Fluctuations about the field average out: the fit's error falls like 1/sqrt(N).
TEST(Kinematics, FitOfANoisyFieldConvergesLikeOneOverRootN) {
  Eigen::Matrix2d A;
  A << 0, 1e-3, 0, 0;  // simple shear
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 100);
  std::normal_distribution<double> noise(0, 1e-2);
  for (int n : {1000, 100000}) {
    std::vector<Eigen::Vector2d> x, v;
    for (int k = 0; k < n; ++k) {
      x.emplace_back(u(rng), u(rng));
      v.push_back(A * x.back() + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    const auto L = fit_L(particles(x, v), 2);
    ASSERT_TRUE(L);
    // Std of a slope: sigma / (sqrt(N) std(x)), std(x) = 100/sqrt(12).
    const double sd = 1e-2 / (std::sqrt(static_cast<double>(n)) * 100 / std::sqrt(12.0));
    EXPECT_LT((L->topLeftCorner(2, 2) - A).cwiseAbs().maxCoeff(), 5 * sd) << n;
  }
}

TEST(Kinematics, FitDeclinesWhatCannotDetermineAGradient) {
  EXPECT_FALSE(fit_L(particles({}, {}), 2));
  EXPECT_FALSE(fit_L(particles({{0, 0}}, {{1, 1}}), 2));
  EXPECT_FALSE(fit_L(particles({{0, 0}, {1, 1}}, {{1, 1}, {2, 2}}), 2));
  // Collinear: the gradient across the line is unknowable.
  EXPECT_FALSE(
      fit_L(particles({{0, 0}, {1, 1}, {2, 2}, {3, 3}}, {{0, 0}, {1, 0}, {2, 0}, {3, 0}}), 2));
  // No velocity column.
  EXPECT_FALSE(fit_L(particles({{0, 0}, {1, 0}, {0, 1}}, {}), 2));
}

TEST(Kinematics, MeanFieldPrefersTheCellThenTheFit) {
  Frame f;
  f.info.dim = 2;
  f.particles = particles({{0, 0}, {1, 0}, {0, 1}}, {{0, 0}, {2, 0}, {0, 0}});
  io::set_mean_field(f);
  ASSERT_EQ(f.info.mean_field, MeanFieldSource::kFit);
  EXPECT_NEAR((*f.info.mean_velocity_gradient)(0, 0), 2.0, 1e-14);
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L(0, 1) = 0.5;
  f.info.cell_velocity_gradient = L;
  io::set_mean_field(f);
  EXPECT_EQ(f.info.mean_field, MeanFieldSource::kCell);
  EXPECT_EQ(*f.info.mean_velocity_gradient, L);
  f.info.cell_velocity_gradient.reset();
  f.particles = particles({{0, 0}}, {});
  io::set_mean_field(f);
  EXPECT_EQ(f.info.mean_field, MeanFieldSource::kNone);
  EXPECT_FALSE(f.info.mean_velocity_gradient);
}

// Affine deformation of a tilted periodic cell: particles keep their fractional coordinates
// plus a drift; some cross the boundary (wrapped back in). The finite difference must give
// the affine velocity L x + drift exactly (L = hdot h^-1), crossing or not, with or without
// image flags.
TEST(Kinematics, FiniteDifferencesFollowParticlesThroughBoundariesOfADeformingCell) {
  const Cell c0 = box2(10, 8, 1, {-5, 2});
  const Cell c1 = box2(10.05, 7.96, 1.2, {-5.02, 2.01});
  const double dt = 0.5;
  const Eigen::Matrix2d h0 = c0.h().topLeftCorner(2, 2), h1 = c1.h().topLeftCorner(2, 2);
  const Eigen::Vector2d o0 = c0.origin().head(2), o1 = c1.origin().head(2);
  const Eigen::Vector2d drift(0.01, -0.004);  // fractional, per dt
  std::vector<Eigen::Vector2d> x0, x1;
  std::vector<Eigen::Vector2i> img1;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 400; ++k) {
    // Some start just inside the upper edges so the drift takes them across.
    Eigen::Vector2d s(k % 4 == 0 ? 0.995 : u(rng), k % 4 == 1 ? 0.002 : u(rng));
    x0.push_back(o0 + h0 * s);
    Eigen::Vector2d s1 = s + drift;
    Eigen::Vector2i im(0, 0);
    for (int q = 0; q < 2; ++q)
      if (s1[q] >= 1) {
        s1[q] -= 1;
        im[q] = 1;
      } else if (s1[q] < 0) {
        s1[q] += 1;
        im[q] = -1;
      }
    x1.push_back(o1 + h1 * s1);
    img1.push_back(im);
  }
  for (bool images : {false, true}) {
    Table now = particles(x0, {});
    Table later = particles(x1, {});
    if (images) {
      auto a = now.add_raw("image", DType::kInt32, Shape::kVector, 2).values<std::int32_t>();
      auto b = later.add_raw("image", DType::kInt32, Shape::kVector, 2).values<std::int32_t>();
      for (std::size_t r = 0; r < x0.size(); ++r) {
        a[2 * r] = a[2 * r + 1] = 0;
        b[2 * r] = img1[r][0];
        b[2 * r + 1] = img1[r][1];
      }
    }
    io::finite_difference_velocity(now, c0, later, c1, dt, true, "test");
    const auto v = now.column(particle_col::kVelocity).values<double>();
    for (std::size_t r = 0; r < x0.size(); ++r) {
      const Eigen::Vector2d s = h0.inverse() * (x0[r] - o0);
      const Eigen::Vector2d expect = ((o1 + h1 * (s + drift)) - x0[r]) / dt;
      EXPECT_NEAR(v[2 * r], expect[0], 1e-12) << r << " images " << images;
      EXPECT_NEAR(v[2 * r + 1], expect[1], 1e-12) << r;
    }
  }
}

TEST(Kinematics, FiniteDifferencesNameAParticleMissingFromThePairedState) {
  const Cell c = box2(10, 10);
  Table now = particles({{1, 1}, {2, 2}, {3, 3}}, {});
  const Table later = particles({{1, 1}, {3, 3}}, {});  // ids 1, 2: id 3 is gone
  try {
    io::finite_difference_velocity(now, c, later, c, 1.0, true, "dump.lammpstrj (steps 0, 100)");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dump.lammpstrj (steps 0, 100): particle 3 is missing"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(io::finite_difference_velocity(now, c, later, c, 0.0, true, "x"), InputError);
}

// A single particle and an empty frame are fine; a tiny cell (particles moving a sizeable
// fraction of it) still resolves crossings by the nearest image.
TEST(Kinematics, FiniteDifferencesAtTheExtremes) {
  const Cell tiny = box2(1e-3, 1e-3);
  Table one = particles({{0.99e-3, 0.5e-3}}, {});
  const Table one_later = particles({{0.09e-3, 0.5e-3}}, {});  // moved +0.1e-3 across x
  io::finite_difference_velocity(one, tiny, one_later, tiny, 1e-3, true, "tiny");
  EXPECT_NEAR(one.column(particle_col::kVelocity).values<double>()[0], 0.1, 1e-9);
  Table none = particles({}, {});
  io::finite_difference_velocity(none, tiny, particles({}, {}), tiny, 1.0, true, "empty");
  EXPECT_EQ(none.column(particle_col::kVelocity).rows(), 0u);
}

#if GRANPIPE_AVX512_DECIMALS
// The mean-field fit's AVX-512 sums (io/src/fit_sums_avx512.cpp), which the sources use where
// the CPU has them, are the one-pass sums up to rounding: for every row count (whole batches
// of eight and every tail), in 2D and 3D, with the cloud 1e8 from the origin; and so is the
// fit made from them.
template <int D>
void check_fit_sums(std::size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> x(n * D), v(n * D);
  for (std::size_t r = 0; r < n; ++r)
    for (int a = 0; a < D; ++a) {
      x[r * D + a] = 1e8 + 100 * u(rng);
      v[r * D + a] = 0.01 * (x[r * D + (a + 1) % D] - 1e8) + 1e-3 * u(rng);
    }
  const auto one = detail::VelocityFitSums<D>::of(x.data(), v.data(), n);
  detail::VelocityFitSums<D> wide;
  io::fit_sums_avx512(x.data(), v.data(), n, wide);
  ASSERT_EQ(wide.n, n);
  EXPECT_EQ(wide.x0, one.x0) << n;
  EXPECT_EQ(wide.v0, one.v0) << n;
  auto near = [&](double a, double b, const char* what) {
    EXPECT_NEAR(a, b, 1e-12 * (1 + std::abs(b))) << what << ", " << D << "D, " << n << " rows";
  };
  for (int a = 0; a < D; ++a) {
    near(wide.sx(a), one.sx(a), "sx");
    near(wide.sv(a), one.sv(a), "sv");
    for (int b = 0; b < D; ++b) {
      near(wide.sxx(a, b), one.sxx(a, b), "sxx");
      near(wide.svx(a, b), one.svx(a, b), "svx");
    }
  }
  near(wide.svv, one.svv, "svv");
  const auto fa = one.fit(), fb = wide.fit();
  ASSERT_EQ(fa.has_value(), fb.has_value()) << n;
  if (fa) {
    EXPECT_LT((fa->L - fb->L).cwiseAbs().maxCoeff(), 1e-9) << D << "D, " << n << " rows";
  }
}

TEST(Kinematics, Avx512FitSumsAreTheOnePassSums) {
  if (!io::lammps::avx512::available()) GTEST_SKIP() << "no AVX-512 here (or GRANPIPE_NO_AVX512)";
  std::mt19937_64 rng(11);
  for (std::size_t n : {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 15, 16, 17, 23, 24, 25, 1000, 100003}) {
    check_fit_sums<2>(n, rng);
    check_fit_sums<3>(n, rng);
  }
}
#endif
