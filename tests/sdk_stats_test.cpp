// Heterogeneity statistics against values derived from the definitions.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <tuple>

#include "granpipe/stats.hpp"

using namespace granpipe;
using namespace granpipe::stats;
using V2 = Eigen::Vector2d;

namespace {
/// splitmix64, written out: the order QuantileSketch's samples must follow.
std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
}  // namespace

TEST(StatsTest, ParticipationNonconformityAlignmentOfAVector) {
  const V2 abar(2, 0), a(3, 4);
  EXPECT_DOUBLE_EQ(participation(a, abar), 6.0 / 4.0);  // (a.abar)/|abar|^2
  EXPECT_DOUBLE_EQ(nonconformity(a, abar), 2.0);        // |(0,4)| / 2
  EXPECT_DOUBLE_EQ(alignment(a, abar), 0.6);            // cos = 3/5
}

TEST(StatsTest, TensorFormsUseTheDoubleContraction) {
  Eigen::Matrix2d L, Lbar;
  L << 1, 2, 3, 4;
  Lbar << 0, 1, 0, 0;
  EXPECT_DOUBLE_EQ(participation(L, Lbar), 2.0);
  EXPECT_DOUBLE_EQ(nonconformity(L, Lbar), std::sqrt(1 + 9 + 16));
  EXPECT_DOUBLE_EQ(alignment(L, Lbar), 2.0 / std::sqrt(30.0));
}

TEST(StatsTest, EdgeCasesAreNaNNotInf) {
  const V2 zero(0, 0), a(1, 1);
  EXPECT_TRUE(std::isnan(participation(a, zero)));
  EXPECT_TRUE(std::isnan(nonconformity(a, zero)));
  EXPECT_TRUE(std::isnan(alignment(a, zero)));
  EXPECT_DOUBLE_EQ(participation(zero, a), 0.0);
  EXPECT_DOUBLE_EQ(nonconformity(zero, a), 0.0);
  EXPECT_TRUE(std::isnan(alignment(zero, a)));
  // Scalars.
  EXPECT_DOUBLE_EQ(participation(3.0, 2.0), 1.5);
  EXPECT_DOUBLE_EQ(nonconformity(3.0, 2.0), 0.0);
  EXPECT_DOUBLE_EQ(alignment(-3.0, 2.0), -1.0);
  EXPECT_TRUE(std::isnan(participation(3.0, 0.0)));
  EXPECT_TRUE(std::isnan(alignment(0.0, 2.0)));
  // 1e200-sized vectors: the alignment must not overflow.
  EXPECT_NEAR(alignment(V2(1e200, 1e200), V2(1e200, 0)), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(alignment(V2(1e-200, 1e-200), V2(1e-200, 0)), std::sqrt(0.5), 1e-15);
}

// Paper Table 4, derived: unit vectors a at angle t to a unit abar have a||abar = cos t,
// a⊥abar = |sin t|, a∘abar = cos t. Aligned set: 1, 0, 0, 1. Uniform directions:
// Mean(cos) = 0, Std(cos) = sqrt(E[cos^2]) = 1/sqrt(2), Mean|sin| = 2/pi, Mean(cos) = 0.
// (The paper prints 1/2 for the Std: that is the variance.)
TEST(StatsTest, ReferenceSetsOfTable4) {
  const V2 abar(1, 0);
  RunningStats par, perp, align;
  for (int k = 0; k < 1000; ++k) {
    par.add(participation(abar, abar));
    perp.add(nonconformity(abar, abar));
    align.add(alignment(abar, abar));
  }
  EXPECT_DOUBLE_EQ(par.mean(), 1.0);
  EXPECT_DOUBLE_EQ(par.std(), 0.0);
  EXPECT_DOUBLE_EQ(perp.mean(), 0.0);
  EXPECT_DOUBLE_EQ(align.mean(), 1.0);

  // Uniform directions, evenly spaced (midpoint rule: errors O(1/N^2)).
  const int n = 100000;
  RunningStats rpar, rperp, ralign;
  for (int k = 0; k < n; ++k) {
    const double t = 2 * M_PI * (k + 0.5) / n;
    const V2 a(std::cos(t), std::sin(t));
    rpar.add(participation(a, abar));
    rperp.add(nonconformity(a, abar));
    ralign.add(alignment(a, abar));
  }
  EXPECT_NEAR(rpar.mean(), 0.0, 1e-12);
  EXPECT_NEAR(rpar.std(), 1.0 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(rperp.mean(), 2.0 / M_PI, 1e-9);
  EXPECT_NEAR(ralign.mean(), 0.0, 1e-12);

  // Random directions: the same values within their standard errors (sigma/sqrt(n)).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 2 * M_PI);
  RunningStats mpar, mperp;
  for (int k = 0; k < n; ++k) {
    const double t = u(rng);
    const V2 a(std::cos(t), std::sin(t));
    mpar.add(participation(a, abar));
    mperp.add(nonconformity(a, abar));
  }
  const double se = 1.0 / std::sqrt(static_cast<double>(n));
  EXPECT_NEAR(mpar.mean(), 0.0, 5 * se * std::sqrt(0.5));
  EXPECT_NEAR(mperp.mean(), 2.0 / M_PI, 5 * se * std::sqrt(0.5 - 4 / (M_PI * M_PI)));
}

TEST(StatsTest, WelfordKeepsDigitsUnderALargeOffset) {
  // 10^7 values 1e8 + (k mod 10): mean 1e8 + 4.5, population variance (10^2 - 1)/12 = 8.25.
  RunningStats s;
  for (int k = 0; k < 10000000; ++k) s.add(1e8 + (k % 10));
  EXPECT_NEAR(s.mean(), 1e8 + 4.5, 1e-6);
  EXPECT_NEAR(s.variance(), 8.25, 1e-6);
  EXPECT_NEAR(s.cov(), std::sqrt(8.25) / (1e8 + 4.5), 1e-15);
}

TEST(StatsTest, MergeEqualsOnePass) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(5, 2);
  RunningStats all, a, b, c;
  for (int k = 0; k < 3000; ++k) {
    const double x = g(rng);
    all.add(x);
    (k < 1000 ? a : k < 1001 ? b : c).add(x);
  }
  a.merge(b);
  a.merge(c);
  EXPECT_EQ(a.count(), all.count());
  EXPECT_NEAR(a.mean(), all.mean(), 1e-12);
  EXPECT_NEAR(a.variance(), all.variance(), 1e-10);
  RunningStats empty;
  empty.merge(all);
  EXPECT_NEAR(empty.mean(), all.mean(), 0);
}

TEST(StatsTest, SmallAndDegenerateSets) {
  RunningStats s;
  EXPECT_TRUE(std::isnan(s.mean()));
  EXPECT_TRUE(std::isnan(s.std()));
  EXPECT_TRUE(std::isnan(s.cov()));
  s.add(4.0);
  EXPECT_DOUBLE_EQ(s.mean(), 4.0);
  EXPECT_DOUBLE_EQ(s.std(), 0.0);
  EXPECT_DOUBLE_EQ(s.cov(), 0.0);
  s.add(kNaN);
  EXPECT_EQ(s.count(), 1);
  EXPECT_EQ(s.nan_count(), 1);
  // Mean ~ 0: Cov has no significant digits and is NaN, not a huge number.
  RunningStats z;
  z.add(-1.0);
  z.add(1.0);
  EXPECT_TRUE(std::isnan(z.cov()));
  // Values spanning 1e-12 ... 1e12 still give the exact mean of a symmetric pair.
  RunningStats w;
  w.add(1e-12);
  w.add(1e12);
  EXPECT_DOUBLE_EQ(w.mean(), 0.5e12 + 0.5e-12);
}

TEST(StatsTest, HistogramQuantilesAndRankedBins) {
  Histogram h(0, 10, 5);
  for (double x : {-1.0, 0.0, 1.9, 2.0, 9.99, 10.0, 11.0, kNaN}) h.add(x);
  EXPECT_EQ(h.counts(), (std::vector<std::int64_t>{2, 1, 0, 0, 2}));
  EXPECT_EQ(h.underflow(), 1);
  EXPECT_EQ(h.overflow(), 1);
  EXPECT_EQ(h.nan_count(), 1);
  EXPECT_THROW(Histogram(0, 1, 0), InputError);

  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4}, 0.5), 2.5);  // numpy.quantile([1,2,3,4], 0.5)
  EXPECT_DOUBLE_EQ(quantile({5, 1, 3}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile({5, 1, 3}, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(quantile({10, 20}, 0.25), 12.5);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));

  // 1..20 in 4 ranked bins: {20..16}, {15..11}, {10..6}, {5..1}; total 210.
  std::vector<double> v;
  for (int k = 1; k <= 20; ++k) v.push_back(k);
  const auto r = ranked_bins(v, 4);
  EXPECT_EQ(r.count, (std::vector<std::int64_t>{5, 5, 5, 5}));
  EXPECT_DOUBLE_EQ(r.share[0], 90.0 / 210.0);
  EXPECT_DOUBLE_EQ(r.share[3], 15.0 / 210.0);
  EXPECT_DOUBLE_EQ(r.mean[1], 13.0);
  // A set summing to 0 has undefined shares.
  const auto z = ranked_bins({1, -1}, 2);
  EXPECT_TRUE(std::isnan(z.share[0]));
  // Fewer values than bins: empty bins have count 0 and NaN mean.
  const auto few = ranked_bins({1}, 3);
  EXPECT_EQ(few.count[0] + few.count[1] + few.count[2], 1);
  // 1..20 unweighted: the top 14 values sum to 20+...+7 = 189 < 210, the top 15 to 195, ...,
  // the top 20 to 210: all of them are needed.
  EXPECT_DOUBLE_EQ(r.whole_fraction, 1.0);
  // Weighted: values {4, 3, 2, -1} with weights {1, 1, 2, 1} contribute {4, 3, 4, -1}, total
  // 10; ranked by value, the top half holds 7/10; the top three already reach 11 >= 10.
  const std::vector<double> w{1, 1, 2, 1};
  const auto rw = ranked_bins({4, 3, 2, -1}, 2, &w);
  EXPECT_DOUBLE_EQ(rw.total, 10.0);
  EXPECT_DOUBLE_EQ(rw.share[0], 0.7);
  EXPECT_DOUBLE_EQ(rw.share[1], 0.3);
  EXPECT_DOUBLE_EQ(rw.mean[1], 0.5);  // means stay by value: (2 - 1)/2
  EXPECT_DOUBLE_EQ(rw.whole_fraction, 0.75);
  EXPECT_THROW(ranked_bins({1, 2}, 2, &w), InputError);
}

TEST(StatsTest, HugeAndTinyMagnitudesKeepParticipationAndNonconformity) {
  // Scale invariance: the same numbers at 1e-200, 1 and 1e200.
  for (double scale : {1e-200, 1.0, 1e200}) {
    const V2 abar(2 * scale, 0), a(3 * scale, 4 * scale);
    EXPECT_NEAR(participation(a, abar), 1.5, 1e-15) << scale;
    EXPECT_NEAR(nonconformity(a, abar), 2.0, 1e-15) << scale;
    EXPECT_NEAR(alignment(a, abar), 0.6, 1e-15) << scale;
  }
  // Nearly parallel: the direct form keeps the tiny perpendicular part.
  EXPECT_NEAR(nonconformity(V2(1.0, 1e-9), V2(1.0, 0.0)), 1e-9, 1e-24);
}

// heterogeneity(): the three measures from one set of dot products, against the three
// functions: to a few ulps on random vectors over magnitudes 1e-70..1e70 and nearly parallel
// pairs; the same NaNs at the edge cases; and the functions themselves at the extremes.
TEST(StatsTest, FusedHeterogeneityEqualsTheThreeFunctions) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1, 1), e(-70, 70);
  auto check = [](const auto& a, const auto& abar) {
    const Heterogeneity h = heterogeneity(a, abar);
    const double p = participation(a, abar), n = nonconformity(a, abar), c = alignment(a, abar);
    // A dot product's rounding is relative to |a| |abar|, not to a . abar: both forms are off
    // by up to a few ulps of |a| / |abar| in par and perp.
    const double scale = a.norm() / abar.norm();
    EXPECT_NEAR(h.par, p, 1e-14 * (std::abs(p) + scale))
        << a.transpose() << " | " << abar.transpose();
    EXPECT_NEAR(h.perp, n, 1e-14 * (std::abs(n) + scale))
        << a.transpose() << " | " << abar.transpose();
    EXPECT_NEAR(h.align, c, 1e-14) << a.transpose() << " | " << abar.transpose();
  };
  for (int k = 0; k < 20000; ++k) {
    const double sa = std::pow(10.0, e(rng)), sb = std::pow(10.0, e(rng));
    check(V2(u(rng), u(rng)) * sa, V2(u(rng), u(rng)) * sb);
    check(Eigen::Vector3d(u(rng), u(rng), u(rng)) * sa,
          Eigen::Vector3d(u(rng), u(rng), u(rng)) * sb);
    const V2 b(u(rng), u(rng));
    check(V2(b * 3.0 + V2(-b[1], b[0]) * 1e-9), b);  // nearly parallel
  }
  for (const double scale : {1e-300, 1e-200, 1e200, 1e300}) {  // beyond 2^250: the functions
    const Heterogeneity h = heterogeneity(V2(3 * scale, 4 * scale), V2(2 * scale, 0));
    EXPECT_NEAR(h.par, 1.5, 1e-15) << scale;
    EXPECT_NEAR(h.perp, 2.0, 1e-15) << scale;
    EXPECT_NEAR(h.align, 0.6, 1e-15) << scale;
  }
  const double nan = kNaN;
  const Heterogeneity zero_abar = heterogeneity(V2(1, 2), V2(0, 0));
  EXPECT_TRUE(std::isnan(zero_abar.par) && std::isnan(zero_abar.perp) &&
              std::isnan(zero_abar.align));
  const Heterogeneity zero_a = heterogeneity(V2(0, 0), V2(1, 2));
  EXPECT_EQ(zero_a.par, 0.0);
  EXPECT_EQ(zero_a.perp, 0.0);
  EXPECT_TRUE(std::isnan(zero_a.align));
  // Non-finite values: whatever the three functions give (they are called).
  auto same = [](double x, double y) { return x == y || (std::isnan(x) && std::isnan(y)); };
  for (const V2& bad : {V2(nan, 1), V2(INFINITY, 1)})
    for (const auto& [a, abar] : {std::pair{bad, V2(1, 2)}, std::pair{V2(1, 2), bad}}) {
      const Heterogeneity h = heterogeneity(a, abar);
      EXPECT_TRUE(same(h.par, participation(a, abar)))
          << a.transpose() << " | " << abar.transpose();
      EXPECT_TRUE(same(h.perp, nonconformity(a, abar)));
      EXPECT_TRUE(same(h.align, alignment(a, abar)));
    }
}

// RunningStats::of (two passes over a batch) against adding the values one at a time: the same
// count and NaN count, mean and variance to rounding, under a large offset too; empty and
// all-NaN batches as add() leaves them; merging batches equals one pass.
TEST(StatsTest, MomentsOfABatchEqualAddingOneByOne) {
  std::mt19937_64 rng(22);
  std::normal_distribution<double> g(0, 1);
  for (const double offset : {0.0, 1e9}) {
    std::vector<double> v(5000);
    for (auto& x : v) x = offset + g(rng);
    v[17] = kNaN;
    v[4000] = kNaN;
    RunningStats one;
    for (double x : v) one.add(x);
    const RunningStats batch = RunningStats::of(v);
    EXPECT_EQ(batch.count(), 4998);
    EXPECT_EQ(batch.nan_count(), 2);
    // The reference in long double: the batch's mean within 3 ulps of it; Welford's update
    // rounds its mean at every value, a walk of sqrt(5000) ulps (1e-5 at offset 1e9).
    long double sum = 0, m2 = 0;
    for (double x : v)
      if (!std::isnan(x)) sum += x;
    const long double mean = sum / 4998;
    for (double x : v)
      if (!std::isnan(x)) m2 += (x - mean) * (x - mean);
    const double ulp = std::nextafter(offset + 1.0, 1e300) - (offset + 1.0);
    EXPECT_NEAR(batch.mean(), static_cast<double>(mean), 3 * ulp);
    EXPECT_NEAR(one.mean(), static_cast<double>(mean), 300 * ulp);
    EXPECT_NEAR(batch.variance(), static_cast<double>(m2 / 4998), 1e-12 * batch.variance());
    EXPECT_NEAR(one.variance(), batch.variance(), (1e-13 + 1e-15 * offset) * batch.variance());
    const double tol = 1e-13 + 3 * ulp;
    RunningStats halves = RunningStats::of(std::span<const double>(v).first(2000));
    halves.merge(RunningStats::of(std::span<const double>(v).subspan(2000)));
    EXPECT_NEAR(halves.mean(), batch.mean(), tol);
    // Chan's merge takes the difference of two means each held to an ulp of the offset.
    EXPECT_NEAR(halves.variance(), batch.variance(), (1e-12 + 1e-17 * offset) * batch.variance());
  }
  EXPECT_EQ(RunningStats::of({}).count(), 0);
  EXPECT_TRUE(std::isnan(RunningStats::of({}).mean()));
  const std::vector<double> nans = {kNaN, kNaN};
  EXPECT_EQ(RunningStats::of(nans).nan_count(), 2);
  EXPECT_TRUE(std::isnan(RunningStats::of(nans).std()));
  const std::vector<double> three = {1.0, 2.0, 6.0};
  EXPECT_DOUBLE_EQ(RunningStats::of(three).mean(), 3.0);
  EXPECT_DOUBLE_EQ(RunningStats::of(three).variance(), 14.0 / 3.0);  // (4 + 1 + 9) / 3
}

// RunningStats::of_columns: each column's moments bit for bit those of the two passes that
// skip NaN (written out here as of() once was), whatever the other columns hold: offsets,
// NaN, infinities, signed zeros, a column of NaN alone.
TEST(StatsTest, MomentsOfColumnsSideBySideAreEachColumnsTwoPasses) {
  const auto two_passes = [](std::span<const double> v) {
    double shift = 0.0, sum = 0.0, m2 = 0.0;
    std::int64_t n = 0;
    for (const double x : v)
      if (std::isfinite(x)) {
        shift = x;
        break;
      }
    for (const double x : v)
      if (!std::isnan(x)) {
        ++n;
        sum += x - shift;
      }
    const double mean = n > 0 ? shift + sum / static_cast<double>(n) : kNaN;
    for (const double x : v)
      if (!std::isnan(x)) m2 += (x - mean) * (x - mean);
    return std::tuple{n, mean, n > 0 ? std::max(0.0, m2 / static_cast<double>(n)) : kNaN};
  };
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  std::mt19937_64 rng(8);
  std::normal_distribution<double> g(0, 1);
  const std::size_t size = 3001;
  std::vector<double> a(size), b(size), c(size, kNaN), d(size);
  for (std::size_t i = 0; i < size; ++i) {
    a[i] = 1e9 + g(rng);
    b[i] = i % 7 == 0 ? kNaN : g(rng);
    d[i] = i % 2 ? -0.0 : 0.0;
  }
  b[0] = kNaN;  // the shift is the first finite value, not the first value
  b[5] = std::numeric_limits<double>::infinity();
  a[100] = -0.0;
  const std::array<std::span<const double>, 4> cols = {a, b, c, d};
  const auto m = RunningStats::of_columns<4>(cols);
  for (std::size_t k = 0; k < 4; ++k) {
    const auto [n, mean, variance] = two_passes(cols[k]);
    EXPECT_EQ(m[k].count(), n) << k;
    EXPECT_EQ(m[k].nan_count(), static_cast<std::int64_t>(size) - n) << k;
    if (n == 0) {
      EXPECT_TRUE(std::isnan(m[k].mean())) << k;
      continue;
    }
    EXPECT_EQ(bits(m[k].mean()), bits(mean)) << k << " " << m[k].mean() << " " << mean;
    if (std::isnan(variance))
      EXPECT_TRUE(std::isnan(m[k].variance())) << k;
    else
      EXPECT_EQ(bits(m[k].variance()), bits(variance)) << k;
    const RunningStats alone = RunningStats::of(cols[k]);
    EXPECT_EQ(bits(alone.mean()), bits(m[k].mean())) << k;
  }
  EXPECT_EQ(RunningStats::of_columns<2>({std::span<const double>{}, {}})[1].count(), 0);
}

// QuantileSketch: exact while the set fits (equal to stats::quantile); beyond, a sample chosen
// by key, identical however the set is split and merged, and within its stated rank error.
TEST(QuantileSketchTest, ExactSmallSetsAndOrderFreeSamples) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(3.0, 2.0);
  std::vector<double> xs(1000);
  for (auto& x : xs) x = g(rng);
  stats::QuantileSketch exact;
  for (std::size_t k = 0; k < xs.size(); ++k) exact.add(xs[k], k);
  exact.add(stats::kNaN, 99999);  // skipped
  EXPECT_EQ(exact.count(), 1000);
  EXPECT_TRUE(exact.exact());
  for (double q : {0.0, 0.25, 0.5, 0.75, 1.0}) EXPECT_EQ(exact.quantile(q), stats::quantile(xs, q));
  EXPECT_TRUE(std::isnan(stats::QuantileSketch().median()));
  stats::QuantileSketch one;
  one.add(4.0, 1);
  EXPECT_EQ(one.median(), 4.0);
  EXPECT_EQ(one.iqr(), 0.0);

  const std::size_t n = 1000000, cap = 16384;
  std::vector<double> big(n);
  for (auto& x : big) x = g(rng);
  stats::QuantileSketch whole(cap), a(cap), b(cap), c(cap);
  for (std::size_t k = 0; k < n; ++k) {
    whole.add(big[k], k);
    (k % 3 == 0 ? a : k % 3 == 1 ? b : c).add(big[n - 1 - k], n - 1 - k);  // other order, split
  }
  stats::QuantileSketch merged(cap);
  merged.merge(c);
  merged.merge(a);
  merged.merge(b);
  EXPECT_FALSE(whole.exact());
  EXPECT_EQ(merged.count(), static_cast<std::int64_t>(n));
  for (double q : {0.1, 0.25, 0.5, 0.75, 0.9}) {
    EXPECT_EQ(whole.quantile(q), merged.quantile(q)) << q;
    // Rank error about 0.5/sqrt(16384) = 0.4%: a few thousandths of sigma here.
    EXPECT_NEAR(whole.quantile(q), stats::quantile(big, q), 0.05) << q;
  }
  // Normal(3, 2): median 3, interquartile range 2 x 1.34898 = 2.69796.
  EXPECT_NEAR(whole.median(), 3.0, 0.05);
  EXPECT_NEAR(whole.iqr(), 2.69796, 0.08);
}

// The sample is exactly the values of the capacity lowest splitmix64 hashes of the keys,
// whatever was asked in between (the cached sample goes stale on add and merge), and a
// cleared sketch is a new one; a sketch of capacity 0 keeps nothing, merged or not.
TEST(QuantileSketchTest, TheSampleIsTheLowestHashesWhateverIsAskedOnTheWay) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::size_t n = 50000, cap = 1000;
  std::vector<std::pair<std::uint64_t, double>> all;
  stats::QuantileSketch s(cap);
  for (int round = 0; round < 2; ++round) {
    all.clear();
    s.clear();
    for (std::size_t k = 0; k < n; ++k) {
      const double v = u(rng);
      all.emplace_back(splitmix(k * 7 + 3), v);
      s.add(v, k * 7 + 3);
      if (k % 9973 == 0) (void)s.median();  // asked on the way: must not freeze the sample
    }
    std::nth_element(all.begin(), all.begin() + cap, all.end());
    std::vector<double> kept;
    for (std::size_t k = 0; k < cap; ++k) kept.push_back(all[k].second);
    for (double q : {0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0})
      EXPECT_EQ(s.quantile(q), stats::quantile(kept, q)) << round << " " << q;
    EXPECT_EQ(s.iqr(), stats::quantile(kept, 0.75) - stats::quantile(kept, 0.25));
    EXPECT_EQ(s.count(), static_cast<std::int64_t>(n));
  }
  // Hashes that are not uniform (add_hashed takes any): all in the histogram's first bucket,
  // the sample is still the capacity lowest.
  stats::QuantileSketch clustered(cap);
  std::vector<double> lowest;
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint64_t hk = (k * 7919) % n;  // a permutation of 0 .. n-1
    clustered.add_hashed(static_cast<double>(hk), hk);
    if (hk < cap) lowest.push_back(static_cast<double>(hk));
  }
  EXPECT_EQ(clustered.median(), stats::quantile(lowest, 0.5));
  EXPECT_EQ(clustered.iqr(), stats::quantile(lowest, 0.75) - stats::quantile(lowest, 0.25));
  stats::QuantileSketch none(0), other(0);
  other.add(1.0, 1);
  none.merge(other);
  EXPECT_TRUE(std::isnan(none.median()));
}

// add_columns is add key by key, in order: the same sample bit for bit, with NaN values and
// all-NaN keys among them, prunes inside a block of 256 (capacity 40: one every 40 kept keys
// or so), a capacity above every count, and none.
TEST(QuantileSketchTest, AddingColumnsIsAddingKeyByKey) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-2, 3);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = 20000;
  std::array<std::vector<double>, 3> cols;
  std::vector<std::uint64_t> keys(n);
  for (std::size_t i = 0; i < n; ++i) {
    keys[i] = i * 31 + 7;
    for (auto& c : cols) c.push_back(u(rng));
    if (i % 17 == 0) cols[1][i] = nan;
    if (i % 101 == 0) cols[0][i] = cols[1][i] = cols[2][i] = nan;  // not counted
  }
  for (const std::size_t cap : {std::size_t{40}, std::size_t{1000}, std::size_t{100000},
                                stats::BasicQuantileSketch<3>::kUnbounded, std::size_t{0}}) {
    stats::BasicQuantileSketch<3> one(cap), columns(cap);
    for (std::size_t i = 0; i < n; ++i) one.add({cols[0][i], cols[1][i], cols[2][i]}, keys[i]);
    // Calls of uneven lengths, as discrete_metric's chunks make them (one of 700 spans blocks).
    for (std::size_t first = 0, len = 1; first < n; first += len, len = len * 3 % 701 + 1) {
      len = std::min(len, n - first);
      columns.add_columns({cols[0].data() + first, cols[1].data() + first, cols[2].data() + first},
                          keys.data() + first, len);
    }
    EXPECT_EQ(columns.count(), one.count()) << cap;
    EXPECT_EQ(columns.exact(), one.exact()) << cap;
    // Equal bits, or NaN both (capacity 0 keeps nothing).
    const auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
    for (int var = 0; var < 3; ++var) {
      const auto a = columns.quartiles(var), b = one.quartiles(var);
      for (int k = 0; k < 3; ++k)
        EXPECT_TRUE(same(a[k], b[k])) << "capacity " << cap << ", variable " << var << ", " << k;
      EXPECT_TRUE(same(columns.quantile(0.1, var), one.quantile(0.1, var))) << cap;
      EXPECT_TRUE(same(columns.quantile(1.0, var), one.quantile(1.0, var))) << cap;
      if (cap != 0) {
        EXPECT_FALSE(std::isnan(a[1])) << cap;
      }
    }
  }
  EXPECT_EQ(stats::BasicQuantileSketch<3>(10).count(), 0);
}

// Three variables in one sample: each one's quantiles are those of its non-NaN values among the
// capacity lowest-hash keys (exact below capacity, NaN apart per variable, all-NaN keys not
// counted), the same however the keys are split and merged.
TEST(QuantileSketchTest, AJointSampleKeepsTheLowestKeysForEveryVariable) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::size_t n = 60000, cap = 2000;
  stats::BasicQuantileSketch<3> whole(cap), a(cap), b(cap);
  std::vector<std::pair<std::uint64_t, std::array<double, 3>>> all;
  for (std::size_t k = 0; k < n; ++k) {
    std::array<double, 3> v = {u(rng), u(rng) + 5, u(rng) - 5};
    if (k % 7 == 0) v[2] = stats::kNaN;                             // one variable undefined
    if (k % 101 == 0) v = {stats::kNaN, stats::kNaN, stats::kNaN};  // all: not a key
    whole.add(v, k);
    (k % 2 ? a : b).add(v, k);
    if (!std::isnan(v[0])) all.push_back({splitmix(k), v});
  }
  a.merge(b);
  EXPECT_EQ(whole.count(), static_cast<std::int64_t>(all.size()));
  std::nth_element(all.begin(), all.begin() + cap, all.end());
  for (int var = 0; var < 3; ++var) {
    std::vector<double> kept;
    for (std::size_t k = 0; k < cap; ++k)
      if (!std::isnan(all[k].second[var])) kept.push_back(all[k].second[var]);
    for (double q : {0.0, 0.25, 0.5, 0.75, 1.0}) {
      EXPECT_EQ(whole.quantile(q, var), stats::quantile(kept, q)) << var << " " << q;
      EXPECT_EQ(a.quantile(q, var), whole.quantile(q, var)) << var << " " << q;
    }
  }
  stats::BasicQuantileSketch<3> small;
  small.add({1.0, stats::kNaN, 3.0}, 1);
  small.add({2.0, stats::kNaN, stats::kNaN}, 2);
  EXPECT_EQ(small.median(0), 1.5);
  EXPECT_TRUE(std::isnan(small.median(1)));
  EXPECT_EQ(small.median(2), 3.0);
  EXPECT_TRUE(small.exact());
}

// quartiles() gives exactly quantile(0.25), quantile(0.5), quantile(0.75), at every size (the
// small sets by the plain path, from 8 on by selections within the median's sides), with ties.
TEST(QuantileSketchTest, QuartilesAtOnceAreTheThreeQuantiles) {
  std::mt19937_64 rng(13);
  std::uniform_int_distribution<int> u(0, 20);
  for (std::size_t n = 0; n < 200; ++n)
    for (int trial = 0; trial < 3; ++trial) {
      stats::QuantileSketch s;
      std::vector<double> v;
      for (std::size_t k = 0; k < n; ++k) {
        v.push_back(trial == 2 ? u(rng) : std::ldexp(u(rng) + 0.5, u(rng) - 10));  // ties in 2
        s.add(v.back(), k);
      }
      const auto q = s.quartiles();
      for (int i = 0; i < 3; ++i) {
        const double want = stats::quantile(v, 0.25 * (i + 1));
        if (std::isnan(want))
          EXPECT_TRUE(std::isnan(q[i])) << n;
        else
          EXPECT_EQ(q[i], want) << n << " " << i;
      }
    }
}

// Large samples take their six order statistics from one pass (a strided sample's windows):
// the quartiles must be the sorted values' type-7 quantiles to the bit, for smooth,
// heavy-tailed, tied, constant and infinite values, sorted input, and an order the stride
// misleads (every strided element huge: each window misses, selection in all of v).
TEST(QuantileSketchTest, QuartilesOfLargeSamplesAreTheSortedValues) {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g(0, 1);
  std::cauchy_distribution<double> c(0, 1);
  std::uniform_int_distribution<int> few(0, 3);
  const double inf = std::numeric_limits<double>::infinity();
  for (const std::size_t n : {4095, 4096, 4097, 5000, 16384, 20011}) {
    for (int kind = 0; kind < 7; ++kind) {
      std::vector<double> v(n);
      for (std::size_t i = 0; i < n; ++i) {
        switch (kind) {
          case 0:
            v[i] = g(rng);
            break;
          case 1:
            v[i] = c(rng);
            break;
          case 2:
            v[i] = few(rng);
            break;
          case 3:
            v[i] = 2.5;
            break;
          case 4:
            v[i] = i % 5 == 0 ? (i % 2 ? inf : -inf) : g(rng);
            break;
          case 5:
            v[i] = static_cast<double>(i);
            break;
          default:
            v[i] = i % (n / 256) == 0 ? 1e300 : g(rng);
            break;
        }
      }
      std::vector<double> sorted = v;
      std::sort(sorted.begin(), sorted.end());
      stats::QuantileSketch s;
      for (std::size_t i = 0; i < n; ++i) s.add(v[i], i);
      const auto q = s.quartiles();
      for (int k = 0; k < 3; ++k) {
        const double h = 0.25 * (k + 1) * static_cast<double>(n - 1);
        const auto lo = static_cast<std::size_t>(std::floor(h));
        const double want =
            sorted[lo] + (h - static_cast<double>(lo)) * (sorted[lo + 1] - sorted[lo]);
        if (std::isnan(want))
          EXPECT_TRUE(std::isnan(q[k])) << n << " kind " << kind << " q" << k;
        else
          EXPECT_EQ(q[k], want) << n << " kind " << kind << " q" << k;
      }
      // The order statistics themselves, on v in its own order (the sketch's sample is in
      // hash order, which no stride misleads): the extremes, and the quartiles' ranks.
      std::vector<double> w = v;
      const auto st = stats::detail::order_statistic_pairs<2>(w, {std::size_t{0}, n - 2});
      EXPECT_EQ(st[0][0], sorted[0]);
      EXPECT_EQ(st[0][1], sorted[1]);
      EXPECT_EQ(st[1][0], sorted[n - 2]);
      EXPECT_EQ(st[1][1], sorted[n - 1]);
      w = v;
      const std::array<std::size_t, 3> ranks = {(n - 1) / 4, (n - 1) / 2, 3 * (n - 1) / 4};
      const auto sq = stats::detail::order_statistic_pairs<3>(w, ranks);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(sq[k][0], sorted[ranks[k]]) << n << " kind " << kind << " rank " << k;
        EXPECT_EQ(sq[k][1], sorted[ranks[k] + 1]) << n << " kind " << kind << " rank " << k;
      }
    }
  }
}

// HeterogeneityStats reports medians and interquartile ranges beside the means.
TEST(QuantileSketchTest, HeterogeneityStatsReportRobustStatistics) {
  stats::HeterogeneityStats h;
  for (double a : {1.0, 2.0, 3.0, 4.0, 100.0}) h.add(a, 2.0);  // participation a / 2
  std::vector<std::pair<std::string, double>> out;
  h.report(out, "x_");
  std::map<std::string, double> m(out.begin(), out.end());
  EXPECT_EQ(out.size(), stats::HeterogeneityStats::names("x_").size());
  EXPECT_DOUBLE_EQ(m.at("x_par_mean"), 11.0);
  EXPECT_DOUBLE_EQ(m.at("x_par_median"), 1.5);  // the outlier does not move it
  EXPECT_DOUBLE_EQ(m.at("x_par_iqr"), 1.0);     // quartiles 1 and 2
  EXPECT_DOUBLE_EQ(m.at("x_align_median"), 1.0);
}
