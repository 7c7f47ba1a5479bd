// The spatial block bootstrap (granpipe/block_bootstrap.hpp) against what follows from its
// definition: the grid, the draws, exact intervals of degenerate sets, the coverage of the
// mean's interval on random sets, and the width that correlated blocks must give.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "granpipe/block_bootstrap.hpp"

using namespace granpipe;
using namespace granpipe::stats;

namespace {

Cell square(double side, double offset = 0.0) {
  return Cell::orthogonal(2, {offset, offset, 0}, {offset + side, offset + side, 1},
                          {true, true, false});
}

BootstrapSettings settings(std::int64_t replicates, double block = 4.0, std::int64_t seed = 1) {
  return {replicates, block, seed};
}

}  // namespace

TEST(BlockBootstrapTest, TheGridFollowsTheSpacingAndEachReplicateDrawsAsManyBlocksAsItHas) {
  // 10,000 particles in a 100 x 100 cell: spacing 1, blocks of 4 -> 25 x 25.
  const BlockBootstrap boot(settings(50), square(100), 2, 10000, 0);
  ASSERT_TRUE(boot.on());
  EXPECT_EQ(boot.blocks(), 625);
  EXPECT_DOUBLE_EQ(boot.block_length(), 4.0);
  ASSERT_EQ(boot.draws().rows(), 50);
  for (Eigen::Index r = 0; r < 50; ++r) EXPECT_EQ(boot.draws().row(r).sum(), 625.0);
  EXPECT_GT(boot.draws().maxCoeff(), 1.0);  // with replacement
  // Blocks: row-major by axis, wrapped periodically.
  const double a[2] = {0.5, 0.5}, b[2] = {4.5, 0.5}, c[2] = {0.5, 4.5}, d[2] = {100.5, -99.5};
  EXPECT_EQ(boot.block_of(a), 0);
  EXPECT_EQ(boot.block_of(b), 1);
  EXPECT_EQ(boot.block_of(c), 25);
  EXPECT_EQ(boot.block_of(d), 0);
  // A cell smaller than a block: one block, every replicate draws it once.
  const BlockBootstrap one(settings(20), square(3), 2, 9, 0);
  EXPECT_EQ(one.blocks(), 1);
  EXPECT_EQ(one.block_of(a), 0);
}

TEST(BlockBootstrapTest, BlocksOfAShearedCellAndAtHugeOffsets) {
  // A cell sheared by 30 along x: the blocks follow its faces (the faces across x are
  // 10^4 / |(30, 100)| = 95.8 apart: 23 blocks), so a point and its image one cell vector
  // away share a block, also 1e8 from the origin.
  for (const double offset : {0.0, 1e8}) {
    Cell::Mat h = Cell::Mat::Identity();
    h(0, 0) = 100;
    h(1, 1) = 100;
    h(0, 1) = 30;
    const Cell cell(2, h, {offset, offset, 0}, {true, true, false});
    const BlockBootstrap boot(settings(10), cell, 2, 10000, 0);
    EXPECT_EQ(boot.blocks(), 23 * 25) << offset;
    const double p[2] = {offset + 10.2, offset + 50.3};
    const double image[2] = {offset + 10.2 + 30, offset + 50.3 + 100};
    EXPECT_EQ(boot.block_of(p), boot.block_of(image)) << offset;
    // Fractional (0.102 - 0.503 * 0.3, 0.503) = (-0.0489 -> 0.9511, 0.503): blocks 21, 12.
    EXPECT_EQ(boot.block_of(p), 12 * 23 + 21) << offset;
  }
}

TEST(BlockBootstrapTest, AnAxisThatIsNotPeriodicClampsInsteadOfWrapping) {
  // A box walled along y: a particle just outside the top wall is in the top row of blocks,
  // not wrapped to the bottom one; along the periodic x it wraps.
  const Cell box = Cell::orthogonal(2, {0, 0, 0}, {100, 100, 1}, {true, false, false});
  const BlockBootstrap boot(settings(10), box, 2, 10000, 0);
  const double above[2] = {0.5, 100.2}, below[2] = {0.5, -0.3}, right[2] = {100.5, 0.5};
  EXPECT_EQ(boot.block_of(above), 24 * 25);
  EXPECT_EQ(boot.block_of(below), 0);
  EXPECT_EQ(boot.block_of(right), 0);
}

TEST(BlockBootstrapTest, ATinyBlockOnALargeFrameIsRefusedNotAllocated) {
  // 10^6 particles with blocks of 10^-3 spacings: 10^12 blocks; the error says what to change.
  try {
    BlockBootstrap(settings(1000, 1e-3), square(1000), 2, 1000000, 0);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("use a larger bootstrap_block or fewer replicates"),
              std::string::npos)
        << e.what();
  }
  // At the limit's other side: 1000 replicates of 625 blocks is 5 MB.
  EXPECT_EQ(BlockBootstrap(settings(1000), square(100), 2, 10000, 0).blocks(), 625);
}

TEST(BlockBootstrapTest, OffOrEmptyGivesNaNAndNoBlocks) {
  const BlockBootstrap off;
  const double x[2] = {1, 1};
  EXPECT_FALSE(off.on());
  EXPECT_EQ(off.block_of(x), -1);
  BlockedMoments m;
  m.add(1.0, off.block_of(x));
  EXPECT_TRUE(m.blocks().empty());
  EXPECT_TRUE(std::isnan(off.intervals(m).mean.lo));
  // On, but no values: NaN.
  const BlockBootstrap on(settings(100), square(10), 2, 100, 0);
  EXPECT_TRUE(std::isnan(on.intervals(BlockedMoments{}).mean.hi));
  // No particles: off.
  EXPECT_FALSE(BlockBootstrap(settings(100), square(10), 2, 0, 0).on());
}

TEST(BlockBootstrapTest, OneBlockGivesTheSetsOwnStatisticsExactly) {
  // Every replicate draws the one block: the interval shrinks to the set's Mean and Std.
  const BlockBootstrap boot(settings(200), square(3), 2, 9, 0);
  BlockedMoments m;
  RunningStats all;
  for (const double v : {1.0, 2.0, 4.0, 8.0}) {
    m.add(v, 0);
    all.add(v);
  }
  const auto i = boot.intervals(m);
  EXPECT_DOUBLE_EQ(i.mean.lo, 3.75);
  EXPECT_DOUBLE_EQ(i.mean.hi, 3.75);
  EXPECT_NEAR(i.std.lo, all.std(), 1e-15);
  EXPECT_NEAR(i.std.hi, all.std(), 1e-15);
  EXPECT_NEAR(i.cov.lo, all.cov(), 1e-15);
}

TEST(BlockBootstrapTest, SeededReproducibleAndDifferentPerSeedAndFrame) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  BlockedMoments m;
  for (int b = 0; b < 625; ++b)
    for (int k = 0; k < 16; ++k) m.add(g(rng), b);
  auto lo = [&](std::int64_t seed, std::int64_t frame) {
    return BlockBootstrap(settings(300, 4.0, seed), square(100), 2, 10000, frame)
        .intervals(m)
        .mean.lo;
  };
  EXPECT_EQ(lo(1, 0), lo(1, 0));
  EXPECT_NE(lo(1, 0), lo(2, 0));
  EXPECT_NE(lo(1, 0), lo(1, 1));
}

TEST(BlockBootstrapTest, TheMeansIntervalIsTheNormalTheoryIntervalForIndependentValues) {
  // Independent N(5, 1) values, 4 per block in 400 blocks: the mean's interval should be
  // mean +- 1.96 s / sqrt(1600) of each set (half-width 0.049), so it covers 5 as often as
  // that interval does (about 95% of sets).
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(5.0, 1.0);
  int covered = 0, normal_covered = 0;
  RunningStats end_error;
  const int sets = 200;
  for (int s = 0; s < sets; ++s) {
    // Each set its own draws (a frame index each), as frames have.
    const BlockBootstrap boot(settings(1000), square(80), 2, 6400, s);  // 20 x 20 blocks
    ASSERT_EQ(boot.blocks(), 400);
    BlockedMoments m;
    RunningStats plain;
    for (int b = 0; b < 400; ++b)
      for (int k = 0; k < 4; ++k) {
        const double v = g(rng);
        m.add(v, b);
        plain.add(v);
      }
    const double half = 1.96 * plain.std() / 40.0;
    const auto i = boot.intervals(m).mean;
    end_error.add(std::abs(i.lo - (plain.mean() - half)) / half);
    end_error.add(std::abs(i.hi - (plain.mean() + half)) / half);
    covered += i.lo <= 5.0 && 5.0 <= i.hi;
    normal_covered += std::abs(plain.mean() - 5.0) <= half;
  }
  // The percentile ends of 1000 replicates scatter by a few % of the half-width.
  EXPECT_LT(end_error.mean(), 0.08);
  EXPECT_LE(std::abs(covered - normal_covered), 4);
  EXPECT_GE(covered, 0.85 * sets);
}

TEST(BlockBootstrapTest, CorrelatedBlocksWidenTheIntervalAsTheyMust) {
  // Every value of a block equal to the block's own N(0, 1) draw: the mean has the spread of
  // 400 values, not of the 6,400 kept, so the interval is about 2 * 1.96 / 20 = 0.196 wide
  // (a bootstrap of single values would give a quarter of that).
  const BlockBootstrap boot(settings(1000), square(80), 2, 6400, 0);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g;
  RunningStats width;
  for (int s = 0; s < 20; ++s) {
    BlockedMoments m;
    for (int b = 0; b < 400; ++b) {
      const double v = g(rng);
      for (int k = 0; k < 16; ++k) m.add(v, b);
    }
    const auto i = boot.intervals(m).mean;
    width.add(i.hi - i.lo);
  }
  EXPECT_NEAR(width.mean(), 2 * 1.96 / 20.0, 0.02);
}

TEST(BlockBootstrapTest, NegativeFractionsAndMergesInHeterogeneityStats) {
  // Two halves of a set merged (as threads do) give the same intervals as one pass, and the
  // negative fraction's interval contains its estimate.
  const BlockBootstrap boot(settings(500), square(40), 2, 1600, 0);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 40);
  std::normal_distribution<double> g(0.5, 1.0);
  HeterogeneityStats whole, a, b;
  for (int k = 0; k < 1600; ++k) {
    const double x[2] = {u(rng), u(rng)};
    const Eigen::Vector2d v(g(rng), g(rng)), mean(1.0, 0.0);
    const int block = boot.block_of(x);
    whole.add(v, mean, block);
    (k % 2 ? a : b).add(v, mean, block);
  }
  a.merge(b);
  std::vector<std::pair<std::string, double>> one, merged;
  append_intervals(one, "", whole, boot);
  append_intervals(merged, "", a, boot);
  ASSERT_EQ(one.size(), heterogeneity_interval_stats("").size() * 2);
  for (std::size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(one[k].first, merged[k].first);
    EXPECT_NEAR(one[k].second, merged[k].second, 1e-12) << one[k].first;
  }
  const double neg = whole.neg_frac();
  EXPECT_EQ(one[12].first, "neg_frac_lo");
  EXPECT_LT(one[12].second, neg);
  EXPECT_GT(one[13].second, neg);
  EXPECT_GT(neg, 0.2);  // P(N(0.5, 1) < 0) = 0.31
}
