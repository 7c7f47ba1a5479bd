// The pair-angle bins of discrete_metric's theta table, without atan2 on the hot path.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace granpipe::plugins {

/// The theta bin of a pair (2D): floor(theta / 90 * bins) with theta = atan2(|l_y|, |l_x|) in
/// degrees, found by comparing |l_y| with tan(edge) |l_x|; within 1e-9 of an edge it takes
/// atan2 itself, so the bin is always the one atan2 gives.
class ThetaBins {
 public:
  /// Bins up to which discrete_metric's vectorised pair loop finds the bin itself (the
  /// default 9; more bins take bin() for every pair).
  static constexpr int kMaxVectorBins = 9;
  explicit ThetaBins(int bins) : bins_(bins), tan_edge_(bins + 1, 0.0) {
    for (int b = 1; b < bins; ++b)
      tan_edge_[b] = std::tan(std::numbers::pi / 2 * static_cast<double>(b) / bins);
  }
  int bin(double lx, double ly) const {
    const double ax = std::abs(lx), ay = std::abs(ly);
    int b = 0;  // edges passed, without a branch per edge
    for (int e = 1; e < bins_; ++e) b += ay >= tan_edge_[e] * ax;
    const bool near_low = b > 0 && std::abs(ay - tan_edge_[b] * ax) <= 1e-9 * ay;
    const bool near_high = b + 1 < bins_ && std::abs(ay - tan_edge_[b + 1] * ax) <= 1e-9 * ay;
    if (!near_low && !near_high) return b;
    const double theta = std::atan2(ay, ax) * 180.0 / std::numbers::pi;
    return std::min(bins_ - 1, static_cast<int>(theta / 90.0 * bins_));
  }

  int bins() const { return bins_; }
  /// tan of edge e (1 <= e < bins), the edge between bins e - 1 and e.
  double tan_edge(int e) const { return tan_edge_[e]; }

 private:
  int bins_;
  std::vector<double> tan_edge_;
};

}  // namespace granpipe::plugins
