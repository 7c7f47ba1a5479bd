// The run's cost summaries (run_costs.hpp) on hand-made figures.
#include "run_costs.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace granpipe;

TEST(RunCosts, StatisticsSkipFramesWithoutATime) {
  const double nan = std::nan("");
  const std::vector<double> t{0.4, nan, 0.1, 0.3, 0.2};
  const std::vector<std::int64_t> peaks{-1, 5, 7, -1, 2};
  const CostStats s = cost_stats(t, peaks);
  EXPECT_EQ(s.frames, 4u);
  EXPECT_DOUBLE_EQ(s.median, 0.25);  // an even count: the middle two's mean
  EXPECT_DOUBLE_EQ(s.mean, 0.25);
  EXPECT_DOUBLE_EQ(s.max, 0.4);
  EXPECT_DOUBLE_EQ(s.total, 1.0);
  EXPECT_EQ(s.peak_max, 7);
  const CostStats none = cost_stats(std::vector<double>{nan}, {});
  EXPECT_EQ(none.frames, 0u);
  EXPECT_TRUE(std::isnan(none.median));
  EXPECT_EQ(none.peak_max, -1);
}

TEST(RunCosts, TheLogLinesGiveMediansSharesAndPeaks) {
  RunCosts c;
  c.read_seconds = {0.002, 0.004, 0.003};
  c.nodes.push_back({"a", {0.030, 0.010, 0.020}, {-1, -1, -1}});
  c.nodes.push_back({"b", {0.060, 0.060, 0.060}, {1000000, 2500000, 0}});
  const auto lines = run_cost_lines(c);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0],
            "time per frame (median of 3 frames): read 3 ms; a 20 ms (25%); b 60 ms (75%)");
  EXPECT_EQ(lines[1], "largest memory peak per node: b +2.5 MB");
  EXPECT_TRUE(run_cost_lines(RunCosts{}).empty());
  EXPECT_EQ(duration_text(12.34), "12.3 s");
  EXPECT_EQ(duration_text(0.000123), "123 us");
}

TEST(RunCosts, AFramesLineSaysWhereEachNodesPeakStood) {
  NodeRecordView a, b, c;
  a.node = "a";
  a.cost = {0.020, 2500000, 1200000000};  // measured: its rise on what was resident
  b.node = "b";
  b.cost = {0.001, 0, -1};  // kept from an earlier run: a rise, no base
  c.node = "c";             // not computed on this frame: left out
  EXPECT_EQ(frame_cost_text(0.003, {a, b, c}),
            "read 3 ms; a 20 ms (+2.5 MB on 1200 MB); b 1 ms (+0 MB)");
}
