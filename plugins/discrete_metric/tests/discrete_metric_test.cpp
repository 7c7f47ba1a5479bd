// discrete_metric: affine fields (exact answers at every rho, across boundaries, in sheared
// cells, beyond half the cell), BFS distances against all-pairs shortest paths, theta bins,
// sampling, threads and the extremes. Each case runs through the real loader.
#include <gtest/gtest.h>
#include <granpipe/graph.hpp>
#include <granpipe/testing.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <tuple>

#include "../batched_bfs.hpp"
#include "../pair_kernel.hpp"
#include "../theta_bins.hpp"

using namespace granpipe;
using namespace granpipe::testing;

namespace {

/// Sets total velocities v = L x (stored positions) and the frame's mean field L.
void affine(SyntheticFrame& f, const Eigen::Matrix2d& L) {
  const auto x = f.particles.column("position").values<double>();
  auto v = f.particles.add_values<double>("velocity", Shape::kVector);
  for (std::size_t k = 0; k < f.particles.rows(); ++k) {
    const Eigen::Vector2d vk = L * Eigen::Vector2d(x[2 * k], x[2 * k + 1]);
    v[2 * k] = vk[0];
    v[2 * k + 1] = vk[1];
  }
  Eigen::Matrix3d L3 = Eigen::Matrix3d::Zero();
  L3.topLeftCorner<2, 2>() = L;
  f.info.mean_velocity_gradient = L3;
  f.info.mean_field = MeanFieldSource::kCell;
}

OutputTables run_dm(const SyntheticFrame& f, std::int64_t rho_max = 10, double sample = 1.0,
                    std::int64_t threads = 1, std::int64_t min_contacts = 0,
                    const std::string& normalisation = "mean_field",
                    const std::string& bfs = "auto", std::int64_t bootstrap = 0,
                    std::int64_t quantile_sample = 16384) {
  const OutputTables coord = coordination(f, min_contacts);
  ParamValues p;
  if (bootstrap > 0) p.set("bootstrap", bootstrap);
  p.set("quantile_sample", quantile_sample);
  p.set("normalisation", normalisation);
  p.set("bfs", bfs);
  p.set("rho_max", rho_max);
  p.set("sample_sources", sample);
  p.set("threads", threads);
  LoadedMeasure m("discrete_metric", p);
  InputTables in;
  in.set("particles", &f.particles);
  in.set("graph", coord.find("graph"));
  return m.compute(f.info, in);
}

double at(const OutputTables& out, const char* col, int rho) {
  return out.find("rho")->column(col).values<double>()[rho - 1];
}

Eigen::Matrix2d shear_rate() {
  Eigen::Matrix2d L;
  L << 0.013, 0.02, -0.004, -0.01;
  return L;
}

/// Shortest path lengths between particle rows by Floyd-Warshall on the contact graph.
std::vector<std::vector<int>> all_pairs(std::size_t n, const Table& contacts) {
  const int inf = 1 << 20;
  std::vector<std::vector<int>> d(n, std::vector<int>(n, inf));
  for (std::size_t k = 0; k < n; ++k) d[k][k] = 0;
  const auto i = contacts.column("i").values<std::int64_t>();
  const auto j = contacts.column("j").values<std::int64_t>();
  for (std::size_t c = 0; c < i.size(); ++c)
    if (i[c] != j[c]) d[i[c]][j[c]] = d[j[c]][i[c]] = 1;
  for (std::size_t m = 0; m < n; ++m)
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = 0; b < n; ++b) d[a][b] = std::min(d[a][b], d[a][m] + d[m][b]);
  return d;
}

/// n disks of radii 0.45-0.65 at uniform random places in an L x L periodic cell (its
/// contacts those within 0.1 of touching), velocities L-bar x plus noise: a disordered graph.
SyntheticFrame random_disks(int n, double side, std::uint64_t seed, const Eigen::Vector2d& offset,
                            double tilt = 0.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  h(0, 0) = h(1, 1) = side;
  h(0, 1) = tilt * side;
  const Cell cell(2, h, Eigen::Vector3d(offset[0], offset[1], 0), {true, true, false});
  Eigen::MatrixXd x(2, n);
  std::vector<double> r(n);
  for (int k = 0; k < n; ++k) {
    const double f0 = u(rng), f1 = u(rng);
    x(0, k) = offset[0] + side * (f0 + tilt * f1);
    x(1, k) = offset[1] + side * f1;
    r[k] = 0.45 + 0.2 * u(rng);
  }
  SyntheticFrame f = make_frame(cell, x, r);
  set_contacts(f, touching_pairs(f, 0.1));
  affine(f, shear_rate());
  std::normal_distribution<double> g(0, 0.01);
  for (auto& c : f.particles.column("velocity").values<double>()) c += g(rng);
  return f;
}

/// Every column of every output table of a and b equal within tol relative to the larger.
void expect_close(const OutputTables& a, const OutputTables& b, double tol) {
  for (const char* port : {"rho", "theta"}) {
    const Table &ta = *a.find(port), &tb = *b.find(port);
    ASSERT_EQ(ta.rows(), tb.rows()) << port;
    for (const Column& ca : ta.columns()) {
      const std::string& name = ca.name();
      if (ca.dtype() != DType::kFloat64) continue;
      const auto va = ca.values<double>(), vb = tb.column(name).values<double>();
      for (std::size_t k = 0; k < va.size(); ++k) {
        if (std::isnan(va[k])) {
          EXPECT_TRUE(std::isnan(vb[k])) << port << "." << name << " row " << k;
          continue;
        }
        EXPECT_NEAR(va[k], vb[k], tol * std::max({1.0, std::abs(va[k]), std::abs(vb[k])}))
            << port << "." << name << " row " << k;
      }
    }
  }
}

}  // namespace

// ThetaBins (comparisons with tan(edge)) gives atan2's bin for every pair: random directions
// over all magnitudes, directions exactly at each edge, the axes, and the zero vector.
TEST(DiscreteMetricTest, ThetaBinsAreAtan2sBins) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1), e(-100, 100);
  for (const int bins : {1, 2, 9, 90, 900}) {
    const plugins::ThetaBins tb(bins);
    auto want = [bins](double lx, double ly) {
      const double theta = std::atan2(std::abs(ly), std::abs(lx)) * 180.0 / std::numbers::pi;
      return std::min(bins - 1, static_cast<int>(theta / 90.0 * bins));
    };
    for (int k = 0; k < 100000; ++k) {
      const double s = std::pow(10.0, e(rng)), lx = u(rng) * s, ly = u(rng) * s;
      ASSERT_EQ(tb.bin(lx, ly), want(lx, ly)) << bins << " " << lx << " " << ly;
    }
    for (int b = 0; b <= bins; ++b) {
      const double a = std::numbers::pi / 2 * b / bins;
      for (const double s : {1e-300, 1.0, 1e300}) {
        const double lx = std::cos(a) * s, ly = std::sin(a) * s;
        EXPECT_EQ(tb.bin(lx, ly), want(lx, ly)) << bins << " edge " << b;
        EXPECT_EQ(tb.bin(-lx, ly), want(-lx, ly)) << bins << " edge " << b;
      }
    }
    EXPECT_EQ(tb.bin(0.0, 0.0), want(0.0, 0.0));
    EXPECT_EQ(tb.bin(3.0, 0.0), 0);
    EXPECT_EQ(tb.bin(0.0, -3.0), bins - 1);
  }
}

// Two doubles are the same value: the same bits, or both NaN (a NaN's payload is not a value).
bool same(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b) ||
         (std::isnan(a) && std::isnan(b));
}

/// Random pairs about the boundaries of `cell` and the extremes evaluate_pairs hands to
/// pair_reference, each pair's every value compared with pair_reference's bit for bit.
template <int D>
void expect_pair_loop_is_reference(const Cell& cell, const Eigen::Matrix<double, D, D>& L,
                                   bool magnitudes, int bins) {
  using V = Eigen::Matrix<double, D, 1>;
  const plugins::ThetaBins tb(bins);
  const plugins::PairFrame<D> f(cell, L, magnitudes, tb);
  std::vector<V> ls, vts, vss;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const V width = cell.h().diagonal().head<D>();
  for (int k = 0; k < 3000; ++k) {  // separations up to 1.5 cells: images on either side
    V l, vt, vs;
    for (int a = 0; a < D; ++a) {
      l[a] = 1.5 * width[a] * u(rng);
      vt[a] = u(rng);
      vs[a] = u(rng);
    }
    ls.push_back(l);
    vts.push_back(vt);
    vss.push_back(vs);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const V one = V::Constant(0.3), zero = V::Zero();
  V on_edge = zero;  // exactly on a theta edge (2D) as far as doubles go
  on_edge[0] = std::cos(std::numbers::pi / 2 * 1 / bins);
  on_edge[1] = std::sin(std::numbers::pi / 2 * 1 / bins);
  V axis = zero;
  axis[0] = 1.0;
  for (const auto& [l, vt, vs] : std::vector<std::tuple<V, V, V>>{
           {one, one, one},                            // v-hat = 0: alignment NaN
           {zero, one, zero},                          // l = 0
           {V::Constant(1e12 * width[0]), one, zero},  // |fraction| beyond 2^30
           {one, V::Constant(1e-300), zero},           // v-hat below 2^-250
           {one, V::Constant(1e300), zero},            // v-hat beyond 2^250
           {V::Constant(1e-300), one, zero},           // L-bar l below 2^-250
           {one, V::Constant(nan), zero},              // NaN velocity
           {V::Constant(nan), one, zero},              // NaN position
           {V::Constant(inf), one, zero},              // infinite separation
           {on_edge, one, zero},                       // on a theta edge
           {axis, one, zero},                          // along an axis
           {V(-axis), V(-one), one}}) {
    ls.push_back(l);
    vts.push_back(vt);
    vss.push_back(vs);
  }
  plugins::PairColumns<D> in;
  in.reserve_more(ls.size());
  for (std::size_t i = 0; i < ls.size(); ++i) {  // as rows s = 0 and t = 1
    double x[2 * D], v[2 * D];
    for (int a = 0; a < D; ++a) {
      x[a] = 0.0;
      x[D + a] = ls[i][a];
      v[a] = vss[i][a];
      v[D + a] = vts[i][a];
    }
    in.push(x, v, 0, 1, i, i);
  }
  plugins::PairResults out;
  plugins::evaluate_pairs<D>(f, in, out);
  for (std::size_t i = 0; i < ls.size(); ++i) {
    const plugins::PairValue p = plugins::pair_reference<D>(f, ls[i], vts[i], vss[i]);
    SCOPED_TRACE(::testing::Message() << "pair " << i << " l " << ls[i].transpose() << " vt "
                                      << vts[i].transpose() << " vs " << vss[i].transpose());
    EXPECT_TRUE(same(out.par[i], p.par)) << out.par[i] << " " << p.par;
    EXPECT_TRUE(same(out.perp[i], p.perp)) << out.perp[i] << " " << p.perp;
    EXPECT_TRUE(same(out.align[i], p.align)) << out.align[i] << " " << p.align;
    EXPECT_TRUE(same(out.length[i], p.length)) << out.length[i] << " " << p.length;
    EXPECT_EQ(out.ill[i] != 0.0, p.ill);
    if constexpr (D == 2) {
      EXPECT_TRUE(same(out.normal[i], p.normal));
      EXPECT_TRUE(same(out.tangential[i], p.tangential));
      EXPECT_TRUE(same(out.normal_mf[i], p.normal_mf));
      EXPECT_TRUE(same(out.tangential_mf[i], p.tangential_mf));
      EXPECT_EQ(out.bin[i], p.bin);
    }
  }
}

// The vectorised pair loop (pair_kernel.hpp) is an optimisation, not a second definition:
// for every pair it gives what the SDK's functions give one pair at a time.
TEST(DiscreteMetricTest, PairLoopGivesTheReferencesBits) {
  Eigen::Matrix3d h2 = Eigen::Matrix3d::Identity();
  h2.topLeftCorner<2, 2>() << 10.0, 3.0, 0.0, 8.0;  // sheared
  Eigen::Matrix3d h3;
  h3 << 7.0, 1.5, -2.0, 0.0, 6.0, 0.7, 0.0, 0.0, 9.0;
  const Cell periodic2(2, h2, Eigen::Vector3d(-5, 2, 0), {true, true, false});
  const Cell walls2(2, h2, Eigen::Vector3d(1e6, -1e6, 0), {true, false, false});
  const Cell periodic3(3, h3, Eigen::Vector3d(0.5, -3, 8), {true, true, true});
  Eigen::Matrix2d L2, shear2 = Eigen::Matrix2d::Zero();
  L2 << 0.013, 0.02, -0.004, -0.01;
  shear2(0, 1) = 1.0;  // rank-deficient: ill-conditioned pairs along x
  Eigen::Matrix3d L3;
  L3 << 0.01, -0.02, 0.003, 0.004, -0.01, 0.002, -0.001, 0.005, 0.0;
  for (const bool magnitudes : {false, true}) {
    for (const int bins : {9, 1, 12}) {  // the loop's own bins, and pair_reference's (12 > 9)
      SCOPED_TRACE(::testing::Message() << "magnitudes " << magnitudes << " bins " << bins);
      expect_pair_loop_is_reference<2>(periodic2, L2, magnitudes, bins);
      expect_pair_loop_is_reference<2>(walls2, shear2, magnitudes, bins);
      expect_pair_loop_is_reference<2>(periodic2, Eigen::Matrix2d::Zero(), magnitudes, bins);
    }
    expect_pair_loop_is_reference<3>(periodic3, L3, magnitudes, 1);
  }
}

// The batched BFS on the quotient graph of a tiny cell (multi-edges through images): each
// (source, vertex) at distance 1..rho_max reported once, at its all-pairs shortest distance.
TEST(DiscreteMetricTest, BatchedBfsReachesWhatShortestPathsReach) {
  const int n = 150, rho_max = 9;
  const SyntheticFrame f = random_disks(n, 10.0, 11, {0, 0});
  const OutputTables coord = coordination(f, 1);  // 1: every contact is on the graph
  const GraphView g(*coord.find("graph"), n);
  const auto d = all_pairs(n, f.contacts);
  plugins::BatchedBfs bfs(g);
  std::vector<std::size_t> sources(n);
  for (int k = 0; k < n; ++k) sources[k] = static_cast<std::size_t>(n - 1 - k);  // any order
  std::vector<std::vector<int>> got(n, std::vector<int>(n, 0));
  for (int first = 0; first < n; first += 64) {
    const int count = std::min(64, n - first);
    int last_depth = 0;
    bfs.run(sources.data() + first, count, rho_max,
            [&](int depth, std::size_t t, std::uint64_t bits) {
              EXPECT_GE(depth, last_depth);  // level by level
              last_depth = depth;
              ASSERT_NE(bits, 0u);
              for (; bits; bits &= bits - 1) {
                const std::size_t s = sources[first + std::countr_zero(bits)];
                EXPECT_EQ(d[s][t], depth) << s << " -> " << t;
                ++got[s][t];
              }
            });
  }
  int reached = 0;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      const bool within = a != b && d[a][b] <= rho_max;
      EXPECT_EQ(got[a][b], within ? 1 : 0) << a << " -> " << b;
      reached += within;
    }
  EXPECT_GT(reached, n * 20);
}

// Where no path can wrap, bfs: auto takes the batched BFS (64 sources at once, l by minimum
// image) and differs from the tree's path sums by rounding only: pair counts exactly, every
// statistic and bootstrap interval to 1e-12, in an orthogonal and a sheared cell far from the
// origin; where a path can wrap (a tiny cell), auto is the tree, bit for bit. And in 3D.
TEST(DiscreteMetricTest, BatchedBfsAgreesWithTheTreeWhereNoPathWraps) {
  for (const double tilt : {0.0, 0.4}) {
    // Sizes kept small enough for the sanitizer build (touching_pairs is O(n^2)).
    const SyntheticFrame f = random_disks(1200, 31.0, 3, {1e6, -2e6}, tilt);
    const OutputTables a = run_dm(f, 7, 1.0, 1, 1, "mean_field", "auto");
    const OutputTables t = run_dm(f, 7, 1.0, 1, 1, "mean_field", "tree");
    EXPECT_EQ(scalar(a, "batched"), 1.0);
    EXPECT_EQ(scalar(t, "batched"), 0.0);
    for (int rho = 1; rho <= 7; ++rho) EXPECT_EQ(at(a, "pairs", rho), at(t, "pairs", rho));
    EXPECT_GT(at(a, "pairs", 7), 3000.0);
    expect_close(a, t, 1e-12);
    // The bootstrap's intervals too: each pair in its lower row's block, whichever end the
    // batched BFS found it from.
    const OutputTables ab = run_dm(f, 7, 1.0, 1, 1, "mean_field", "auto", 40);
    const OutputTables tb = run_dm(f, 7, 1.0, 1, 1, "mean_field", "tree", 40);
    ASSERT_TRUE(ab.find("rho")->has("par_mean_lo"));
    expect_close(ab, tb, 1e-12);
    // On two threads the same bits: a source's sums are written by its own chunk alone.
    expect_close(ab, run_dm(f, 7, 1.0, 2, 1, "mean_field", "auto", 40), 0.0);
    // Two threads: the same bits.
    const OutputTables a2 = run_dm(f, 7, 1.0, 2, 1, "mean_field", "auto");
    for (int rho = 1; rho <= 7; ++rho)
      for (const char* c : {"par_mean", "par_std", "perp_mean", "align_mean", "par_median"})
        EXPECT_EQ(at(a, c, rho), at(a2, c, rho)) << c << rho;
  }
  // 3D: random spheres in a periodic cube, v = L x + noise.
  {
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> noise(0, 0.01);
    const int n = 1000;
    const double side = 10.7;
    Eigen::MatrixXd x(3, n);
    std::vector<double> r(n);
    for (int k = 0; k < n; ++k) {
      x.col(k) << side * u(rng), side * u(rng), side * u(rng);
      r[k] = 0.5 + 0.2 * u(rng);
    }
    SyntheticFrame f3 =
        make_frame(Cell::orthogonal(3, {0, 0, 0}, {side, side, side}, {true, true, true}), x, r);
    set_contacts(f3, touching_pairs(f3, 0.15));
    Eigen::Matrix3d L;
    L << 0.01, 0.02, 0.0, -0.004, -0.01, 0.003, 0.001, 0.0, 0.005;
    auto v = f3.particles.add_values<double>("velocity", Shape::kVector);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d vk = L * x.col(k);
      for (int q = 0; q < 3; ++q) v[3 * k + q] = vk[q] + noise(rng);
    }
    f3.info.mean_velocity_gradient = L;
    f3.info.mean_field = MeanFieldSource::kCell;
    const OutputTables a3 = run_dm(f3, 3, 1.0, 1, 1, "mean_field", "auto");
    const OutputTables t3 = run_dm(f3, 3, 1.0, 1, 1, "mean_field", "tree");
    EXPECT_EQ(scalar(a3, "batched"), 1.0);
    EXPECT_GT(at(a3, "pairs", 3), 1000.0);
    for (int rho = 1; rho <= 3; ++rho) EXPECT_EQ(at(a3, "pairs", rho), at(t3, "pairs", rho));
    expect_close(a3, t3, 1e-12);
  }
  // Every position unwrapped 8e13 cell widths out (as a long run's xu can be): the branch
  // vectors keep a few digits, but fractional coordinates there have too few left to be sure
  // of the image, so auto takes the tree.
  {
    SyntheticFrame far = random_disks(400, 20.0, 6, {0, 0});
    EXPECT_EQ(scalar(run_dm(far, 3, 1.0, 1, 1, "mean_field", "auto"), "batched"), 1.0);
    auto x = far.particles.column("position").values<double>();
    for (std::size_t k = 0; k < x.size(); k += 2) x[k] += 20.0 * 8e13;
    EXPECT_EQ(scalar(run_dm(far, 3, 1.0, 1, 1, "mean_field", "auto"), "batched"), 0.0);
    // A position that is not a number (after the contacts were found): the tree, and its
    // pairs' statistics NaN, never inf.
    SyntheticFrame bad = random_disks(400, 20.0, 6, {0, 0});
    bad.particles.column("position").values<double>()[0] = std::nan("");
    const OutputTables b = run_dm(bad, 3, 1.0, 1, 1, "mean_field", "auto");
    EXPECT_EQ(scalar(b, "batched"), 0.0);
    EXPECT_GT(at(b, "pairs", 1), 0.0);
    EXPECT_FALSE(std::isinf(at(b, "par_mean", 1)));
  }
  const SyntheticFrame tiny = random_disks(150, 10.0, 5, {0, 0});
  const OutputTables a = run_dm(tiny, 8, 1.0, 1, 1, "mean_field", "auto");
  const OutputTables t = run_dm(tiny, 8, 1.0, 1, 1, "mean_field", "tree");
  EXPECT_EQ(scalar(a, "batched"), 0.0);
  expect_close(a, t, 0.0);
}

TEST(DiscreteMetricTest, AffineMotionIsConformingAtEveryRho) {
  // A 6 x 6 hexagonal lattice on the torus: at rho = 10 the pairs span more than the cell,
  // and every path that crosses the boundary must carry the mean field's image velocity.
  SyntheticFrame f = hexagonal_lattice(6, 6, {1e8, -1e8});
  affine(f, shear_rate());
  const OutputTables out = run_dm(f);
  EXPECT_EQ(at(out, "pairs", 1), 108.0);  // the contacts
  int diameter = 0;
  while (diameter < 10 && at(out, "pairs", diameter + 1) > 0) ++diameter;
  EXPECT_GE(diameter, 3);  // beyond half the 6 x 6 cell
  for (int r = 1; r <= diameter; ++r) {
    EXPECT_NEAR(at(out, "par_mean", r), 1.0, 1e-6) << r;
    EXPECT_NEAR(at(out, "par_std", r), 0.0, 1e-6) << r;
    EXPECT_NEAR(at(out, "perp_mean", r), 0.0, 1e-6) << r;
    EXPECT_NEAR(at(out, "align_mean", r), 1.0, 1e-9) << r;
    EXPECT_EQ(at(out, "neg_frac", r), 0.0) << r;
  }
  // Beyond the diameter no pairs; their statistics are NaN, not numbers.
  EXPECT_EQ(at(out, "pairs", diameter + 1), 0.0);
  EXPECT_TRUE(std::isnan(at(out, "par_mean", diameter + 1)));
  // Every unordered pair of the 36 particles is at some rho (graph distance on the torus).
  double total = 0;
  for (int r = 1; r <= 10; ++r) total += at(out, "pairs", r);
  EXPECT_EQ(total, 36.0 * 35.0 / 2.0);
  EXPECT_NEAR(at(out, "length_mean", 1), 1.0, 1e-6);
  // The flattened series.
  EXPECT_EQ(scalar(out, "pairs_rho1"), 108.0);
}

TEST(DiscreteMetricTest, AffineMotionInAShearedTriclinicCell) {
  // The hexagonal lattice in a cell whose top edge is shifted by 3 spacings (a lattice
  // vector): the same contacts, a triclinic h.
  const int nx = 6, ny = 6;
  const double s = std::sqrt(3.0) / 2.0;
  Eigen::MatrixXd x(2, nx * ny);
  for (int b = 0; b < ny; ++b)
    for (int a = 0; a < nx; ++a) x.col(b * nx + a) << a + 0.5 * b, b * s;
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  h(0, 0) = nx;
  h(0, 1) = 0.5 * ny;
  h(1, 1) = ny * s;
  SyntheticFrame f = make_frame(Cell(2, h, Eigen::Vector3d::Zero(), {true, true, false}), x,
                                std::vector<double>(nx * ny, 0.5));
  set_contacts(f, touching_pairs(f));
  ASSERT_EQ(f.contacts.rows(), 108u);
  affine(f, shear_rate());
  const OutputTables out = run_dm(f, 4);  // the lattice's graph diameter on this torus
  for (int r = 1; r <= 4; ++r) {
    ASSERT_GT(at(out, "pairs", r), 0.0) << r;
    EXPECT_NEAR(at(out, "par_mean", r), 1.0, 1e-12) << r;
    EXPECT_NEAR(at(out, "perp_mean", r), 0.0, 1e-12) << r;
  }
}

TEST(DiscreteMetricTest, RhoBeyondHalfATinyCell) {
  // A 2 x 2 lattice: rho = 1 reaches particles through several images; an affine field
  // still gives v-hat = L l along every path.
  SyntheticFrame f = hexagonal_lattice(2, 2);
  affine(f, shear_rate());
  const OutputTables out = run_dm(f, 4);
  EXPECT_EQ(at(out, "pairs", 1), 6.0);  // 4 particles, all pairs adjacent
  EXPECT_NEAR(at(out, "par_mean", 1), 1.0, 1e-12);
  EXPECT_NEAR(at(out, "perp_mean", 1), 0.0, 1e-12);
  EXPECT_EQ(at(out, "pairs", 2), 0.0);
}

TEST(DiscreteMetricTest, DistancesMatchAllPairsShortestPaths) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 3; ++trial) {
    const int n = 120;
    Eigen::MatrixXd x(2, n);
    std::vector<double> r(n);
    for (int k = 0; k < n; ++k) {
      x.col(k) << 10 * u(rng), 10 * u(rng);
      r[k] = 0.45 + 0.2 * u(rng);
    }
    SyntheticFrame f =
        make_frame(Cell::orthogonal(2, {0, 0, 0}, {10, 10, 1}, {true, true, false}), x, r);
    set_contacts(f, touching_pairs(f, 0.1));
    affine(f, shear_rate());
    const OutputTables out = run_dm(f, 12, 1.0, 1, 1);  // min_contacts 1: only isolated go
    const auto d = all_pairs(n, f.contacts);
    std::vector<double> expect(13, 0.0);
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b)
        if (d[a][b] >= 1 && d[a][b] <= 12) ++expect[d[a][b]];
    for (int rho = 1; rho <= 12; ++rho)
      EXPECT_EQ(at(out, "pairs", rho), expect[rho]) << "trial " << trial << " rho " << rho;
  }
}

TEST(DiscreteMetricTest, ThetaBinsMatchTheMeanFieldForAffineMotion) {
  SyntheticFrame f = hexagonal_lattice(8, 8);
  Eigen::Matrix2d L;
  L << 0.5, 0.0, 0.0, -1.0;
  affine(f, L);
  const OutputTables out = run_dm(f, 3);
  const Table& t = *out.find("theta");
  ASSERT_EQ(t.rows(), 27u);
  const auto pairs = t.column("pairs").values<std::int64_t>();
  const auto nrm = t.column("normal").values<double>();
  const auto nmf = t.column("normal_mean_field").values<double>();
  const auto tan = t.column("tangential").values<double>();
  const auto tmf = t.column("tangential_mean_field").values<double>();
  int filled = 0;
  for (std::size_t q = 0; q < t.rows(); ++q) {
    if (pairs[q] == 0) {
      EXPECT_TRUE(std::isnan(nrm[q]));
      continue;
    }
    ++filled;
    EXPECT_NEAR(nrm[q], nmf[q], 1e-12);
    EXPECT_NEAR(tan[q], tmf[q], 1e-12);
  }
  EXPECT_GT(filled, 5);
  // rho = 1, theta = 0 (pairs along x): v-hat . eta = 0.5 |l| = 0.5 l^1; over l^1 L22 = -0.5.
  EXPECT_NEAR(nrm[0], 0.5 / -1.0, 1e-12);
}

/// A 40 x 40 hexagonal lattice in the affine field of shear_rate() with non-affine
/// fluctuations (28,800 pairs at rho = 6, more than the medians' default sample).
static SyntheticFrame noisy_lattice() {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> g(0, 0.01);
  SyntheticFrame f = hexagonal_lattice(40, 40);
  affine(f, shear_rate());
  auto v = f.particles.column("velocity").values<double>();
  for (auto& c : v) c += g(rng);
  return f;
}

TEST(DiscreteMetricTest, ThreadsDoNotChangeTheResultsAndSamplingEstimatesThem) {
  const SyntheticFrame f = noisy_lattice();
  const OutputTables one = run_dm(f, 6, 1.0, 1), two = run_dm(f, 6, 1.0, 2);
  // Medians and quartiles too: at rho = 6 (28,800 pairs) they come from the bounded sample,
  // which is the same for any thread count.
  for (const char* c : {"pairs", "par_mean", "par_std", "perp_mean", "align_mean", "neg_frac",
                        "par_median", "par_iqr", "perp_median", "align_iqr", "ill_conditioned"})
    for (int r = 1; r <= 6; ++r) ASSERT_EQ(at(one, c, r), at(two, c, r)) << c << r;
  EXPECT_GT(at(one, "pairs", 6), 16384.0);
  EXPECT_NEAR(at(one, "par_median", 1), 1.0, 0.05);
  // Half the sources: the means within a few percent, the pair counts estimated.
  const OutputTables half = run_dm(f, 6, 0.5, 2);
  for (int r = 1; r <= 6; ++r) {
    EXPECT_NEAR(at(half, "pairs", r) / at(one, "pairs", r), 1.0, 0.1) << r;
    EXPECT_NEAR(at(half, "par_mean", r), at(one, "par_mean", r), 0.05) << r;
  }
  EXPECT_NEAR(scalar(half, "sample_fraction"), 0.5, 0.05);
  // The same seed gives the same sample.
  EXPECT_EQ(at(run_dm(f, 6, 0.5, 1), "par_mean", 3), at(half, "par_mean", 3));
}

// quantile_sample: the medians and quartiles from that many pairs per rho (the lowest key
// hashes), exact up to it, none at 0; every other column the same bits whatever it is.
TEST(DiscreteMetricTest, QuantileSampleTradesTheMediansCostForTheirAccuracy) {
  const SyntheticFrame f = noisy_lattice();
  auto run = [&](std::int64_t sample, std::int64_t threads) {
    return run_dm(f, 6, 1.0, threads, 0, "mean_field", "auto", 0, sample);
  };
  const OutputTables standard = run(16384, 1), none = run(0, 1), small = run(256, 1),
                     exact = run(1000000000, 1), exact2 = run(1000000000, 2), one = run(1, 1);
  const char* quantiles[] = {"par_median", "par_iqr",      "perp_median",
                             "perp_iqr",   "align_median", "align_iqr"};
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  int compared = 0;
  for (const Column& col : standard.find("rho")->columns()) {
    const std::string& name = col.name();
    if (col.dtype() != DType::kFloat64 ||
        std::find(std::begin(quantiles), std::end(quantiles), name) != std::end(quantiles))
      continue;
    ++compared;
    for (int r = 1; r <= 6; ++r)
      for (const OutputTables* o : {&none, &small, &exact, &one})
        ASSERT_EQ(bits(at(standard, name.c_str(), r)), bits(at(*o, name.c_str(), r)))
            << name << " rho " << r;
  }
  EXPECT_GE(compared, 10);  // pairs, the means and Stds, neg_frac, length, ill_conditioned
  ASSERT_GT(at(standard, "pairs", 6), 16384.0);  // sampled there by default
  ASSERT_LT(at(standard, "pairs", 1), 16384.0);  // exact there
  for (const char* q : quantiles)
    for (int r = 1; r <= 6; ++r) {
      EXPECT_TRUE(std::isnan(at(none, q, r))) << q << r;
      EXPECT_EQ(at(exact, q, r), at(exact2, q, r)) << q << r;  // threads: the same bits
      if (at(standard, "pairs", r) <= 16384.0) {
        EXPECT_EQ(at(standard, q, r), at(exact, q, r)) << q << r;
      }
    }
  // Sampled, each median within its rank error of the exact one: 0.5/sqrt(k) of the ranks,
  // a fraction of the interquartile range (half the ranks). The bound takes four times it.
  for (const char* q : {"par_median", "perp_median", "align_median"}) {
    const std::string iqr = std::string(q).replace(std::string(q).find("median"), 6, "iqr");
    const double spread = at(exact, iqr.c_str(), 6);
    EXPECT_LT(std::abs(at(standard, q, 6) - at(exact, q, 6)), 4 * 0.5 / 128 / 0.5 * spread) << q;
    EXPECT_LT(std::abs(at(small, q, 6) - at(exact, q, 6)), 4 * 0.5 / 16 / 0.5 * spread) << q;
    EXPECT_NE(at(small, q, 6), at(exact, q, 6)) << q;  // the sample was taken
  }
  // The smallest sample, one pair a rho: its values are every quartile (IQR 0), finite.
  for (int r = 1; r <= 6; ++r)
    for (const char* v : {"par", "perp", "align"}) {
      EXPECT_TRUE(std::isfinite(at(one, (std::string(v) + "_median").c_str(), r))) << v << r;
      EXPECT_EQ(at(one, (std::string(v) + "_iqr").c_str(), r), 0.0) << v << r;
    }
}

TEST(DiscreteMetricTest, NoMeanFieldOrZeroMeanFieldIsUndefinedNeverInf) {
  SyntheticFrame f = hexagonal_lattice(4, 4);
  affine(f, Eigen::Matrix2d::Zero());
  OutputTables out = run_dm(f, 2);
  EXPECT_EQ(at(out, "pairs", 1), 48.0);
  EXPECT_TRUE(std::isnan(at(out, "par_mean", 1)));
  EXPECT_TRUE(std::isnan(out.find("theta")->column("normal").values<double>()[0]));
  f.info.mean_velocity_gradient.reset();
  out = run_dm(f, 2);
  EXPECT_TRUE(std::isnan(at(out, "align_mean", 1)));
  EXPECT_FALSE(std::isinf(at(out, "par_mean", 1)));
}

TEST(DiscreteMetricTest, EmptyFramesAndRattlers) {
  SyntheticFrame e = make_frame(Cell::orthogonal(2, {0, 0, 0}, {1, 1, 1}, {true, true, false}),
                                Eigen::MatrixXd(2, 0), {});
  affine(e, shear_rate());
  OutputTables out = run_dm(e, 3);
  EXPECT_EQ(at(out, "pairs", 1), 0.0);
  EXPECT_EQ(scalar(out, "sources"), 0.0);
  Eigen::MatrixXd x(2, 2);
  x << 1, 5, 1, 5;
  SyntheticFrame r =
      make_frame(Cell::orthogonal(2, {0, 0, 0}, {9, 9, 1}, {true, true, false}), x, {0.5, 0.5});
  affine(r, shear_rate());
  out = run_dm(r, 3);
  EXPECT_EQ(at(out, "pairs", 1), 0.0);
  EXPECT_TRUE(std::isnan(at(out, "par_mean", 1)));
}

// Simple shear L = [[0, g], [0, 0]] is rank-deficient: L l = (g l_y, 0) vanishes for the
// lattice's bonds along x. On the hexagonal lattice (bonds at 0, 60 and 120 degrees) a third of
// the contacts are so: with the paper's normalisation their participation is undefined (NaN,
// left out); by magnitudes it is sin^2(theta): 0, 3/4, 3/4, mean 1/2, median 3/4.
TEST(DiscreteMetricTest, SimpleShearIsIllConditionedForBondsAlongTheFlow) {
  SyntheticFrame f = hexagonal_lattice(8, 8);
  Eigen::Matrix2d L;
  L << 0, 0.01, 0, 0;
  affine(f, L);
  const OutputTables paper = run_dm(f, 1), robust = run_dm(f, 1, 1.0, 1, 0, "magnitudes");
  for (const OutputTables* o : {&paper, &robust})
    EXPECT_NEAR(at(*o, "ill_conditioned", 1), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(at(paper, "par_mean", 1), 1.0, 1e-9);  // the defined two thirds
  EXPECT_NEAR(at(paper, "par_median", 1), 1.0, 1e-9);
  EXPECT_NEAR(at(robust, "par_mean", 1), 0.5, 1e-9);
  EXPECT_NEAR(at(robust, "par_std", 1), std::sqrt(1.0 / 8.0), 1e-9);  // values 0, 3/4, 3/4
  EXPECT_NEAR(at(robust, "par_median", 1), 0.75, 1e-9);
  EXPECT_NEAR(at(robust, "par_iqr", 1), 0.75, 1e-9);  // quartiles 0 and 3/4
  EXPECT_NEAR(at(robust, "perp_mean", 1), 0.0, 1e-9);
  EXPECT_NEAR(at(robust, "align_mean", 1), 1.0, 1e-9);
  // A general (full-rank) L: by magnitudes, affine motion gives |L l|^2 / (|L| |l|)^2 <= 1.
  const OutputTables full = run_dm(f, 3, 1.0, 1, 0, "magnitudes");
  EXPECT_EQ(at(full, "ill_conditioned", 1), 1.0 / 3.0);
  for (int r = 1; r <= 3; ++r) {
    EXPECT_LE(at(full, "par_mean", r), 1.0 + 1e-12) << r;
    EXPECT_GE(at(full, "par_mean", r), 0.0) << r;
  }
}
