// Contact detection from geometry against a brute force over images, at the extremes.
#include <gtest/gtest.h>

#include <random>
#include <set>
#include <tuple>

#include "granpipe_io/contact_detection.hpp"

using namespace granpipe;

namespace {

Table particles(const std::vector<std::array<double, 3>>& x, const std::vector<double>& r, int d) {
  Table t(RowKind::kParticle, x.size(), d);
  auto pos = t.add_values<double>("position", Shape::kVector);
  auto rad = t.add_values<double>("radius");
  for (std::size_t k = 0; k < x.size(); ++k) {
    for (int a = 0; a < d; ++a) pos[k * d + a] = x[k][a];
    rad[k] = r[k];
  }
  return t;
}

using Key = std::tuple<std::int64_t, std::int64_t, std::array<int, 3>>;

/// Every (i <= j, image) with a gap below 0, images up to +-m on periodic axes.
std::set<Key> brute(const Table& p, const Cell& c, int m) {
  const int d = c.dim();
  const auto x = p.column("position").values<double>();
  const auto r = p.column("radius").values<double>();
  std::set<Key> out;
  for (std::size_t i = 0; i < r.size(); ++i)
    for (std::size_t j = i; j < r.size(); ++j)
      for (int s0 = -m; s0 <= m; ++s0)
        for (int s1 = -m; s1 <= m; ++s1)
          for (int s2 = (d == 3 ? -m : 0); s2 <= (d == 3 ? m : 0); ++s2) {
            std::array<int, 3> s{s0, s1, s2};
            bool skip = false;
            for (int a = 0; a < d; ++a) skip |= !c.periodic(a) && s[a] != 0;
            if (skip || (i == j && s <= std::array<int, 3>{0, 0, 0})) continue;
            Eigen::Vector3d dx = Eigen::Vector3d::Zero();
            for (int a = 0; a < d; ++a) dx[a] = x[j * d + a] - x[i * d + a];
            for (int a = 0; a < d; ++a) dx += c.h().col(a) * s[a];
            if (dx.head(d).norm() < r[i] + r[j]) out.insert({i, j, s});
          }
  return out;
}

std::set<Key> detected(const Table& p, const Cell& c) {
  const Table t = io::detect_contacts(p, c, 0.0);
  const int d = c.dim();
  const auto i = t.column("i").values<std::int64_t>();
  const auto j = t.column("j").values<std::int64_t>();
  const auto s = t.column("shift").values<std::int32_t>();
  std::set<Key> out;
  for (std::size_t k = 0; k < t.rows(); ++k) {
    std::array<int, 3> sh{0, 0, 0};
    for (int a = 0; a < d; ++a) sh[a] = s[k * d + a];
    EXPECT_TRUE(out.insert({i[k], j[k], sh}).second) << "a contact found twice";
    if (k) {  // the table's order is the particles', whatever the binning
      EXPECT_LE(std::make_pair(i[k - 1], j[k - 1]), std::make_pair(i[k], j[k]));
    }
  }
  return out;
}

}  // namespace

TEST(ContactDetectionTest, ASingleParticleWiderThanItsCellTouchesItsImages) {
  // Cell 0.8 x 5, radius 0.5: it overlaps its images at +-x (one contact, counted once),
  // and not those at +-y.
  const Cell c =
      Cell::orthogonal(2, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.8, 5, 1), {true, true, false});
  const Table p = particles({{0.3, 2, 0}}, {0.5}, 2);
  const auto got = detected(p, c);
  EXPECT_EQ(got, brute(p, c, 3));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(std::get<2>(*got.begin()), (std::array<int, 3>{1, 0, 0}));
}

TEST(ContactDetectionTest, TinyTriclinicCellsCountEveryImage) {
  // A strongly sheared 2D cell smaller than the reach in both directions, and a 3D one:
  // several images of the same pair are distinct contacts.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::Matrix3d h2;
  h2 << 1.1, 0.9, 0, 0, 1.3, 0, 0, 0, 1;
  const Cell c2(2, h2, Eigen::Vector3d(-3, 7, 0), {true, true, false});
  Eigen::Matrix3d h3;
  h3 << 1.6, 0.7, -0.4, 0, 1.5, 0.6, 0, 0, 1.4;
  const Cell c3(3, h3, Eigen::Vector3d::Zero(), {true, true, true});
  for (const Cell* c : {&c2, &c3}) {
    std::vector<std::array<double, 3>> x;
    std::vector<double> r;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d s(u(rng), u(rng), u(rng));
      const Eigen::Vector3d p = c->origin() + c->h() * s;
      x.push_back({p[0], p[1], p[2]});
      r.push_back(0.5 + 0.2 * u(rng));  // reach up to 1.4: beyond the cell in every direction
    }
    const Table p = particles(x, r, c->dim());
    const auto ref = brute(p, *c, 4);
    EXPECT_GT(ref.size(), 8u) << "the case must have many image contacts";
    EXPECT_EQ(detected(p, *c), ref) << c->dim() << "D";
  }
}

TEST(ContactDetectionTest, RandomDensePackingsAndNonPeriodicAxes) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(0, 1);
  for (bool periodic_y : {true, false}) {
    const Cell c = Cell::orthogonal(2, Eigen::Vector3d::Zero(), Eigen::Vector3d(12, 9, 1),
                                    {true, periodic_y, false});
    std::vector<std::array<double, 3>> x;
    std::vector<double> r;
    for (int k = 0; k < 150; ++k) {
      x.push_back({12 * u(rng), 9 * u(rng), 0});
      r.push_back(0.3 + 0.3 * u(rng));
    }
    const Table p = particles(x, r, 2);
    EXPECT_EQ(detected(p, c), brute(p, c, 1)) << "periodic y: " << periodic_y;
  }
}

TEST(ContactDetectionTest, HugeOffsetsEmptyAndUnwrappedPositions) {
  // 1e8 away from the origin, and positions stored unwrapped (outside the cell): the same
  // contacts as at the origin, with shifts relative to the stored positions.
  const double off = 1e8;
  const Cell c = Cell::orthogonal(2, Eigen::Vector3d(off, off, 0),
                                  Eigen::Vector3d(off + 10, off + 10, 1), {true, true, false});
  const Table p = particles({{off + 0.2, off + 5, 0}, {off + 9.5 + 20, off + 5, 0}}, {0.5, 0.5},
                            2);  // second: 2 cells out
  const Table t = io::detect_contacts(p, c, 0.0);
  ASSERT_EQ(t.rows(), 1u);
  EXPECT_EQ(t.column("shift").values<std::int32_t>()[0], -3);  // x_j + h(-3) = off + (-0.5)
  EXPECT_NEAR(t.column("overlap").values<double>()[0], 0.3, 1e-6);
  EXPECT_EQ(io::detect_contacts(particles({}, {}, 2), c, 0.0).rows(), 0u);
  EXPECT_EQ(io::detect_contacts(particles({{off + 1, off + 1, 0}}, {0.5}, 2), c, 0.0).rows(), 0u);
  EXPECT_THROW(io::detect_contacts(particles({{1, 1, 0}}, {-1.0}, 2), c, 0.0), InputError);
  // A tolerance turns a small gap into a contact.
  const Cell c0 =
      Cell::orthogonal(2, Eigen::Vector3d::Zero(), Eigen::Vector3d(10, 10, 1), {true, true, false});
  const Table gap = particles({{1, 1, 0}, {2.001, 1, 0}}, {0.5, 0.5}, 2);
  EXPECT_EQ(io::detect_contacts(gap, c0, 0.0).rows(), 0u);
  EXPECT_EQ(io::detect_contacts(gap, c0, 0.002).rows(), 1u);
}
