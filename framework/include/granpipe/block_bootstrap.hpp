// A spatial block bootstrap: 95% confidence intervals of a frame's Mean, Std, Cov and negative
// fractions. Neighbouring particles, contacts and cells are correlated (a force chain, a
// microband), so resampling single values would understate the spread; the frame's cell is
// cut into square (cubic) blocks a few particle spacings wide, and each replicate draws as
// many blocks as the grid has, with replacement, keeping every value of a block drawn.
//
// A measure offering it declares `bootstrap_params()`, builds one BlockBootstrap per frame,
// gives each value its block (`block_of` its particle's, contact's or cell's position), and
// writes `<stat>_lo` and `<stat>_hi` beside each statistic (framework/SDK.md "Confidence
// intervals").
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "granpipe/cell.hpp"
#include "granpipe/param.hpp"
#include "granpipe/quantile_sketch.hpp"
#include "granpipe/schema.hpp"
#include "granpipe/stats.hpp"

namespace granpipe::stats {

/// A two-sided interval; NaN ends when undefined (no values, bootstrap off).
struct Interval {
  double lo = kNaN, hi = kNaN;
};

/// What a measure offering the bootstrap declares among its parameters, and reads back.
struct BootstrapSettings {
  std::int64_t replicates = 0;  ///< 0: off (no interval columns)
  double block = 4.0;           ///< block edge in mean particle spacings (V/N)^(1/d)
  std::int64_t seed = 1;

  /// From a measure's parameters; off where they lack "bootstrap" (a measure constructed
  /// by hand, not through the loader, which fills in every default).
  static BootstrapSettings from(const ParamValues& p) {
    if (!p.has("bootstrap")) return {};
    return {p.get_int("bootstrap"), p.get_float("bootstrap_block"), p.get_int("bootstrap_seed")};
  }
};

inline std::vector<ParamSpec> bootstrap_params() {
  return {
      {"bootstrap",
       ParamType::kInt,
       std::int64_t{0},
       "",
       0.0,
       1e6,
       {},
       "replicates of the spatial block bootstrap giving <stat>_lo and <stat>_hi, the 95% "
       "interval of each Mean, Std, Cov and negative fraction (0: off; 1000 is usual)"},
      {"bootstrap_block",
       ParamType::kFloat,
       4.0,
       "1",
       1e-3,
       {},
       {},
       "bootstrap block edge in mean particle spacings (V/N)^(1/d), about a diameter in a "
       "dense packing"},
      {"bootstrap_seed",
       ParamType::kInt,
       std::int64_t{1},
       "",
       0.0,
       {},
       {},
       "seed of the bootstrap's draws (with the frame index: a run is reproducible)"},
  };
}

/// The blocks of one frame and the replicates' draws of them.
class BlockBootstrap {
 public:
  static constexpr double kLevel = 0.95;
  /// The most the replicates' draws may take (1 GiB: 1000 replicates of 134,000 blocks).
  static constexpr double kMaxDrawBytes = 1024.0 * 1024 * 1024;

  /// Off: block_of gives -1 and every interval is NaN.
  BlockBootstrap() = default;

  /// The grid over `cell` (its first `dim` axes) with blocks about `s.block` spacings wide
  /// (at least one per axis), `particles` setting the spacing, and `s.replicates` draws
  /// seeded by `s.seed` and `frame_index`.
  BlockBootstrap(const BootstrapSettings& s, const Cell& cell, int dim, std::size_t particles,
                 std::int64_t frame_index)
      : dim_(dim), cell_(cell) {
    if (s.replicates <= 0 || particles == 0) return;
    const double volume = cell.volume();
    if (!(volume > 0.0) || !std::isfinite(volume)) return;
    const double spacing = std::pow(volume / static_cast<double>(particles), 1.0 / dim);
    length_ = s.block * spacing;
    double cells = 1;
    for (int a = 0; a < dim; ++a) {
      // The distance between the faces across axis a: 1 / |row a of h^-1|.
      const double width = 1.0 / cell.h_inverse().row(a).head(dim).norm();
      const double n = std::max(1.0, std::floor(width / length_));
      cells *= n;
      per_axis_[a] = static_cast<int>(std::min(n, 1e9));
    }
    // The draw matrix is replicates x blocks doubles: a tiny block on a large frame would ask
    // for terabytes (or overflow the count), so it is refused with what to change.
    const double bytes = cells * static_cast<double>(s.replicates) * sizeof(double);
    if (cells > 1e9 || bytes > kMaxDrawBytes)
      throw InputError("bootstrap: " + std::to_string(s.replicates) + " replicates of " +
                       std::to_string(cells) + " blocks (bootstrap_block " +
                       std::to_string(s.block) + " spacings) need " +
                       std::to_string(bytes / (1 << 30)) +
                       " GiB of draws; use a larger bootstrap_block or fewer replicates");
    const int blocks = static_cast<int>(cells);
    draws_ = Eigen::MatrixXd::Zero(s.replicates, blocks);
    // splitmix64 (a counter through its mixer): the same draws on every platform and build.
    const std::uint64_t base = QuantileSketch::hash(static_cast<std::uint64_t>(s.seed)) ^
                               static_cast<std::uint64_t>(frame_index);
    std::uint64_t counter = base;
    for (Eigen::Index r = 0; r < draws_.rows(); ++r)
      for (int k = 0; k < blocks; ++k) {
        counter += 0x9E3779B97F4A7C15ULL;
        const std::uint64_t u = QuantileSketch::hash(counter);
        // Uniform in [0, blocks): 53 random bits as a double in [0, 1), exact in IEEE.
        const double f = static_cast<double>(u >> 11) * 0x1.0p-53;
        draws_(r, std::min<Eigen::Index>(blocks - 1, static_cast<Eigen::Index>(f * blocks))) += 1.0;
      }
  }

  bool on() const { return draws_.size() > 0; }
  int blocks() const { return static_cast<int>(draws_.cols()); }
  std::int64_t replicates() const { return draws_.rows(); }
  double block_length() const { return length_; }
  /// Replicate r drew block b draws()(r, b) times; each row sums to blocks().
  const Eigen::MatrixXd& draws() const { return draws_; }

  /// The block of a position (dim components; wrapped into the cell, clamped along an axis
  /// that is not periodic); -1 when off or for a non-finite position.
  int block_of(const double* x) const {
    if (!on()) return -1;
    int block = 0;
    for (int a = dim_ - 1; a >= 0; --a) {
      double f = 0.0;
      for (int q = 0; q < dim_; ++q) f += cell_.h_inverse()(a, q) * (x[q] - cell_.origin()[q]);
      if (!std::isfinite(f)) return -1;
      f = cell_.periodic(a) ? f - std::floor(f) : std::clamp(f, 0.0, 1.0);
      const int i = std::min(per_axis_[a] - 1, static_cast<int>(f * per_axis_[a]));
      block = block * per_axis_[a] + i;
    }
    return block;
  }

  /// The intervals of a variable's Mean, Std and Cov (Cov as RunningStats::cov).
  struct Moments {
    Interval mean, std, cov;
  };
  Moments intervals(const BlockedMoments& m) const {
    Moments out;
    if (!on()) return out;
    RunningStats all;
    for (const auto& b : m.blocks()) all.merge(b);
    if (all.count() == 0) return out;
    // Sums about the whole mean m0, so a replicate's mean is m0 + S1/N without cancellation.
    const double m0 = all.mean();
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(blocks(), 3);
    for (std::size_t b = 0; b < m.blocks().size() && b < static_cast<std::size_t>(blocks()); ++b) {
      const RunningStats& s = m.blocks()[b];
      if (s.count() == 0) continue;
      const double n = static_cast<double>(s.count()), d = s.mean() - m0;
      sums(static_cast<Eigen::Index>(b), 0) = n;
      sums(static_cast<Eigen::Index>(b), 1) = n * d;
      sums(static_cast<Eigen::Index>(b), 2) = s.variance() * n + n * d * d;
    }
    const Eigen::MatrixXd rep = draws_ * sums;
    std::vector<double> mean, std, cov;
    for (Eigen::Index r = 0; r < rep.rows(); ++r) {
      const double n = rep(r, 0);
      if (!(n > 0.0)) continue;
      const double d = rep(r, 1) / n;
      const double var = std::max(0.0, rep(r, 2) / n - d * d);
      const double mu = m0 + d, sd = std::sqrt(var);
      mean.push_back(mu);
      std.push_back(sd);
      const double rms = std::sqrt(var + mu * mu);
      if (std::abs(mu) > 1e-12 * rms) cov.push_back(sd / mu);
    }
    out.mean = percentile(mean);
    out.std = percentile(std);
    out.cov = percentile(cov);
    return out;
  }

 private:
  /// The percentile interval, when at least half the replicates give a value.
  Interval percentile(std::vector<double>& v) const {
    if (v.size() * 2 < static_cast<std::size_t>(replicates()) || v.empty()) return {};
    const double tail = (1.0 - kLevel) / 2.0;
    return {quantile_in_place(v, tail), quantile_in_place(v, 1.0 - tail)};
  }

  int dim_ = 2;
  Cell cell_;
  double length_ = kNaN;
  int per_axis_[3] = {1, 1, 1};
  Eigen::MatrixXd draws_;  ///< replicate r drew block b draws_(r, b) times
};

/// The interval columns of statistics `stats` (e.g. {"n_eff_mean", "n_eff_std"}): each
/// followed by `_lo`, `_hi`, in that order (what append_interval writes).
inline std::vector<std::string> interval_names(const std::vector<std::string>& stats) {
  std::vector<std::string> out;
  for (const auto& s : stats) {
    out.push_back(s + "_lo");
    out.push_back(s + "_hi");
  }
  return out;
}

template <class List>
void append_interval(List& out, const std::string& stat, const Interval& i) {
  out.push_back({stat + "_lo", i.lo});
  out.push_back({stat + "_hi", i.hi});
}

/// The interval columns of `stats` for an output declaration: written only when the
/// bootstrap is on (required = false), so a run without it stores no NaN columns.
inline std::vector<ColumnSpec> interval_columns(const std::vector<std::string>& stats,
                                                const std::string& unit = "1") {
  std::vector<ColumnSpec> out;
  for (const auto& name : interval_names(stats)) {
    const bool lo = name.ends_with("_lo");
    ColumnSpec c{name, DType::kFloat64, Shape::kScalar, unit,
                 std::string(lo ? "lower" : "upper") +
                     " end of the 95% block-bootstrap "
                     "interval of " +
                     name.substr(0, name.size() - 3) + " (with bootstrap > 0)"};
    c.required = false;
    out.push_back(std::move(c));
  }
  return out;
}

/// The statistics HeterogeneityStats::report writes that have intervals: Mean and Std of
/// par, perp and align, and neg_frac.
inline std::vector<std::string> heterogeneity_interval_stats(const std::string& prefix) {
  return {prefix + "par_mean",   prefix + "par_std",   prefix + "perp_mean", prefix + "perp_std",
          prefix + "align_mean", prefix + "align_std", prefix + "neg_frac"};
}

/// Appends the intervals of heterogeneity_interval_stats(prefix), each `_lo` then `_hi`.
template <class List>
void append_intervals(List& out, const std::string& prefix, const HeterogeneityStats& h,
                      const BlockBootstrap& boot) {
  const auto par = boot.intervals(h.par_blocks), perp = boot.intervals(h.perp_blocks),
             align = boot.intervals(h.align_blocks), neg = boot.intervals(h.negative_blocks);
  append_interval(out, prefix + "par_mean", par.mean);
  append_interval(out, prefix + "par_std", par.std);
  append_interval(out, prefix + "perp_mean", perp.mean);
  append_interval(out, prefix + "perp_std", perp.std);
  append_interval(out, prefix + "align_mean", align.mean);
  append_interval(out, prefix + "align_std", align.std);
  append_interval(out, prefix + "neg_frac", neg.mean);
}

}  // namespace granpipe::stats
