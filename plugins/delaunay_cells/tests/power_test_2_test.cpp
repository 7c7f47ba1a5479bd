// The 2D power test's static filter (power_test_2.hpp) against CGAL's own predicate: the same
// sign on every call a triangulation makes and on near-degenerate cases built to defeat a
// filter whose bound is too small, and the same triangulation.

#include <gtest/gtest.h>

#include <CGAL/Regular_triangulation_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <random>
#include <tuple>
#include <vector>

#include "../power_test_2.hpp"

namespace {

using granpipe::plugins::EpickStaticPower2;
using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;
using WP = Epick::Weighted_point_2;
using Static = EpickStaticPower2::Power_side_of_oriented_power_circle_2;

struct Tally {
  std::size_t calls = 0, certified = 0, disagreements = 0;
};
Tally g_tally;

// Epick answering with CGAL's predicate, and tallying what the filter says on every call.
struct CheckingKernel : Epick {
  struct Power_side_of_oriented_power_circle_2 : Epick::Power_side_of_oriented_power_circle_2 {
    using Exact = Epick::Power_side_of_oriented_power_circle_2;
    using Exact::operator();
    result_type operator()(const WP& p, const WP& q, const WP& r, const WP& t) const {
      const result_type exact = Exact::operator()(p, q, r, t);
      ++g_tally.calls;
      g_tally.disagreements += Static()(p, q, r, t) != exact;
      int sign = 0;
      g_tally.certified += Static::certified_sign(p, q, r, t, sign);
      return exact;
    }
  };
  Power_side_of_oriented_power_circle_2 power_side_of_oriented_power_circle_2_object() const {
    return {};
  }
};

using Disk = std::tuple<double, double, double>;  // x, y, weight

// Every triangle as its corners' indices, rotated to start at the smallest (orientation
// kept), sorted: the triangulation as a set, whatever order CGAL lists its faces in.
template <class Gt>
std::vector<std::array<std::size_t, 3>> triangles(const std::vector<Disk>& disks) {
  using Vb =
      CGAL::Triangulation_vertex_base_with_info_2<std::size_t, Gt,
                                                  CGAL::Regular_triangulation_vertex_base_2<Gt>>;
  using Fb = CGAL::Regular_triangulation_face_base_2<Gt>;
  using Tri = CGAL::Regular_triangulation_2<Gt, CGAL::Triangulation_data_structure_2<Vb, Fb>>;
  std::vector<std::pair<typename Gt::Weighted_point_2, std::size_t>> pts;
  for (const auto& [x, y, w] : disks)
    pts.emplace_back(typename Gt::Weighted_point_2(typename Gt::Point_2(x, y), w), pts.size());
  Tri tri;
  tri.insert(pts.begin(), pts.end());
  std::vector<std::array<std::size_t, 3>> out;
  for (auto f : tri.finite_face_handles()) {
    std::array<std::size_t, 3> v{f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
    std::rotate(v.begin(), std::min_element(v.begin(), v.end()), v.end());
    out.push_back(v);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<Disk> polydisperse(std::size_t n, double side, double offset, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, side), rad(0.28, 0.85);
  std::vector<Disk> d;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = rad(rng);
    d.emplace_back(offset + pos(rng), offset + pos(rng), r * r);
  }
  return d;
}

std::vector<Disk> square_lattice(int side, double offset, double weight) {
  std::vector<Disk> d;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) d.emplace_back(offset + i, offset + j, weight);
  return d;
}

// Each case's triangulation made through the checking kernel, then through the filtered one.
void expect_same_as_cgal(const std::vector<Disk>& disks, double least_certified) {
  g_tally = {};
  const auto with_cgal = triangles<CheckingKernel>(disks);
  EXPECT_GT(g_tally.calls, disks.size());
  EXPECT_EQ(g_tally.disagreements, 0u);
  EXPECT_GE(static_cast<double>(g_tally.certified), least_certified * g_tally.calls);
  EXPECT_EQ(triangles<EpickStaticPower2>(disks), with_cgal);
  EXPECT_EQ(triangles<Epick>(disks), with_cgal);
}

TEST(PowerTest2, AgreesWithCgalOnEveryCallOfARandomPolydispersePacking) {
  // Nearly every call of a generic set is certified: the filter is where the time goes.
  expect_same_as_cgal(polydisperse(20000, 120.0, 0.0, 1), 0.99);
}

TEST(PowerTest2, AgreesWithCgalFarFromTheOrigin) {
  // 1e6 away the differences keep about 8 fewer bits: the bound still certifies most calls.
  expect_same_as_cgal(polydisperse(5000, 60.0, 1.0e6, 2), 0.9);
}

TEST(PowerTest2, CocircularLatticesAreLeftToCgal) {
  // Equal weights on a square lattice: every square's four corners are on one circle, an
  // exactly zero determinant the filter must not sign. Unequal rows of weights too.
  expect_same_as_cgal(square_lattice(60, 0.0, 0.25), 0.0);
  expect_same_as_cgal(square_lattice(40, 1.0e6, 0.25), 0.0);
  std::vector<Disk> rows = square_lattice(40, 0.0, 0.0);
  for (std::size_t k = 0; k < rows.size(); ++k) std::get<2>(rows[k]) = 0.1 * (k % 3);
  expect_same_as_cgal(rows, 0.0);
}

TEST(PowerTest2, NearlyZeroDeterminantsGetCgalsSign) {
  // t on the power circle of p, q, r up to a few ulps: a determinant of the size of its own
  // rounding error, where a bound too small would certify the wrong sign. Also at 1e6 and
  // at 1e-80 (outside the bound's range: always left to CGAL).
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(0.0, 6.283185307179586), jitter(-4.0, 4.0);
  const Epick::Power_side_of_oriented_power_circle_2 exact;
  for (const double scale : {1.0, 1.0e6, 1.0e-80}) {
    std::size_t certified = 0;
    for (int k = 0; k < 20000; ++k) {
      const double cx = scale * 3.0, cy = -scale * 1.5, radius = scale * 1.7;
      auto on_circle = [&](double a, double w) {
        return WP(Epick::Point_2(cx + radius * std::cos(a), cy + radius * std::sin(a)), w);
      };
      // Equal weights keep the power circle the circumcircle; t then moves by ulps.
      const double w = scale * scale * 0.04;
      const WP p = on_circle(angle(rng), w), q = on_circle(angle(rng), w),
               r = on_circle(angle(rng), w);
      const WP t0 = on_circle(angle(rng), w);
      const double ulp = std::nextafter(std::abs(t0.x()), 1e300) - std::abs(t0.x());
      const WP t(Epick::Point_2(t0.x() + jitter(rng) * ulp, t0.y()), w);
      ASSERT_EQ(Static()(p, q, r, t), exact(p, q, r, t)) << "scale " << scale << ", case " << k;
      int sign = 0;
      certified += Static::certified_sign(p, q, r, t, sign);
    }
    // Built to be hard: some of these the filter must leave to CGAL, and outside its range all.
    if (scale == 1.0e-80) {
      EXPECT_EQ(certified, 0u);
    } else {
      EXPECT_LT(certified, 20000u);
    }
  }
}

}  // namespace
