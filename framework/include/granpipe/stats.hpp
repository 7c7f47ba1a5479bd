// Heterogeneity statistics of a local quantity against its assembly average (paper eqs. 7-9,
// MEASURES.md "Heterogeneity"), and the set statistics built on them.
//
// Edge-case contract (tested in tests/sdk_stats_test.cpp):
//  - |abar| = 0: participation, non-conformity and alignment are NaN (undefined).
//  - |a| = 0:    participation 0, non-conformity 0, alignment NaN (no direction).
//  - scalars:    participation a/abar, non-conformity 0, alignment sgn(a*abar) (NaN as above).
//  - RunningStats skips NaN values (counted in nan_count()), so undefined alignments do not
//    poison a mean; an empty set has NaN mean and std, a single value has std 0.
//  - Std is the population standard deviation (divide by n): the sets are whole assemblies.
//  - Cov = Std/Mean is NaN when the set is empty or |Mean| <= 1e-12 * rms, where the mean
//    has no significant digits left.
// Note on the paper's Table 4: for uniformly random unit vectors the exact
// Std(a || abar) is 1/sqrt(2) (Var = 1/2); the printed 1/2 is the variance.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "granpipe/error.hpp"
#include "granpipe/quantile_sketch.hpp"

namespace granpipe::stats {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// a . b for scalars, vectors and tensors alike (tensors: A_pq B_pq).
template <class A, class B>
double inner(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return (a.derived().array() * b.derived().array()).sum();
}

namespace detail {
/// Largest |component|: dividing by it before squaring keeps |x|^2 finite for values up to
/// DBL_MAX and nonzero down to the smallest normals (the measures are scale-invariant).
template <class A>
double max_abs(const Eigen::MatrixBase<A>& a) {
  return a.size() ? a.derived().array().abs().maxCoeff() : 0.0;
}
}  // namespace detail

/// Participation a || abar = (a . abar) / |abar|^2 (eq. 7).
template <class A, class B>
double participation(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& abar) {
  const double t = detail::max_abs(abar);
  if (!(t > 0.0) || !std::isfinite(t)) return kNaN;
  const auto as = (a.derived().array() / t).matrix();
  const auto bs = (abar.derived().array() / t).matrix();
  return inner(as, bs) / inner(bs, bs);
}

/// Non-conformity a ⊥ abar = |a - (a||abar) abar| / |abar| (eq. 8), evaluated in that direct
/// form (not sqrt(|a|^2 - ...), which cancels when a is nearly parallel to abar).
template <class A, class B>
double nonconformity(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& abar) {
  const double t = detail::max_abs(abar);
  if (!(t > 0.0) || !std::isfinite(t)) return kNaN;
  const auto as = (a.derived().array() / t).matrix();
  const auto bs = (abar.derived().array() / t).matrix();
  const double bb = inner(bs, bs);
  const double par = inner(as, bs) / bb;
  const double r2 = ((as.array() - par * bs.array()).square()).sum();
  return std::sqrt(r2 / bb);
}

/// Alignment a ∘ abar = (a . abar) / (|a| |abar|) (eq. 9), the cosine between them.
template <class A, class B>
double alignment(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& abar) {
  const double s = detail::max_abs(a), t = detail::max_abs(abar);
  if (!(s > 0.0) || !(t > 0.0) || !std::isfinite(s) || !std::isfinite(t)) return kNaN;
  const auto as = (a.derived().array() / s).matrix();
  const auto bs = (abar.derived().array() / t).matrix();
  const double c = inner(as, bs) / std::sqrt(inner(as, as) * inner(bs, bs));
  return std::clamp(c, -1.0, 1.0);
}

/// The three measures of one value at once.
struct Heterogeneity {
  double par, perp, align;
};

namespace detail {
/// heterogeneity()'s rare path, kept out of line so that its common one inlines.
template <class A, class B>
[[gnu::noinline]] Heterogeneity heterogeneity_apart(const Eigen::MatrixBase<A>& a,
                                                    const Eigen::MatrixBase<B>& abar) {
  return {participation(a, abar), nonconformity(a, abar), alignment(a, abar)};
}
}  // namespace detail

/// participation, nonconformity and alignment of a against abar from one set of dot
/// products: three divisions and two square roots where the three functions above take
/// about twenty. Equal to them to a few ulps (tests/sdk_stats_test.cpp); outside the range
/// where the products cannot overflow or underflow (|components| within 2^±250), and for
/// non-finite values, it is them.
template <class A, class B>
inline Heterogeneity heterogeneity(const Eigen::MatrixBase<A>& a,
                                   const Eigen::MatrixBase<B>& abar) {
  constexpr double lo = 0x1p-250, hi = 0x1p250;
  const double s = detail::max_abs(a), t = detail::max_abs(abar);
  if (!(t >= lo && t <= hi) || !(s <= hi) || (s != 0.0 && s < lo)) [[unlikely]]
    return detail::heterogeneity_apart(a, abar);
  const double bb = inner(abar, abar), ab = inner(a, abar), aa = inner(a, a);
  const double inv_bb = 1.0 / bb;
  const double par = ab * inv_bb;
  const double r2 = ((a.derived().array() - par * abar.derived().array()).square()).sum();
  const double align = s > 0.0 ? std::clamp(ab / std::sqrt(aa * bb), -1.0, 1.0) : kNaN;
  return {par, std::sqrt(r2 * inv_bb), align};
}

/// Scalar forms: a/abar, 0, sgn(a abar).
inline double participation(double a, double abar) {
  return abar != 0.0 ? a / abar : kNaN;
}
inline double nonconformity(double a, double abar) {
  (void)a;
  return abar != 0.0 ? 0.0 : kNaN;
}
inline double alignment(double a, double abar) {
  if (a == 0.0 || abar == 0.0 || std::isnan(a) || std::isnan(abar)) return kNaN;
  return (a > 0.0) == (abar > 0.0) ? 1.0 : -1.0;
}

/// Count, mean and M2 by Welford's update; merge by Chan et al.'s pairwise formula, so that
/// per-thread partial sums combine exactly as a sequential pass would to rounding.
class RunningStats {
 public:
  void add(double x) {
    if (std::isnan(x)) {
      ++nan_count_;
      return;
    }
    ++n_;
    const double delta = x - mean_;
    mean_ += delta / static_cast<double>(n_);
    m2_ += delta * (x - mean_);
  }
  /// The moments of a batch of values in two passes (the sum, then the squares about the
  /// mean): no division per value, and at least as accurate as adding them one at a time;
  /// equal to that to rounding. NaN is counted apart, as add() does.
  static RunningStats of(std::span<const double> values) { return of_columns<1>({values})[0]; }
  /// of() of K columns of one length at once, each the same to the bit: the columns' sums run
  /// side by side, so each add waits on its own column's last, not on the other columns'
  /// (a column alone is bound by the add's latency, several share it).
  template <std::size_t K>
  static std::array<RunningStats, K> of_columns(const std::array<std::span<const double>, K>& c) {
    std::array<RunningStats, K> r{};
    const std::size_t size = K > 0 ? c[0].size() : 0;
    // Summed about each column's first finite value, so that an offset far above the spread
    // (positions 1e9 from the origin) costs no digits of the mean.
    std::array<double, K> shift{}, sum{}, m2{};
    std::array<std::int64_t, K> n{};
    for (std::size_t k = 0; k < K; ++k)
      for (const double x : c[k])
        if (std::isfinite(x)) {
          shift[k] = x;
          break;
        }
    // A NaN adds +0.0, which leaves a sum unchanged (no sum here is ever -0.0).
    for (std::size_t i = 0; i < size; ++i)
      for (std::size_t k = 0; k < K; ++k) {
        const double x = c[k][i];
        const bool number = !std::isnan(x);
        sum[k] += number ? x - shift[k] : 0.0;
        n[k] += number;
      }
    for (std::size_t k = 0; k < K; ++k) {
      r[k].n_ = n[k];
      r[k].nan_count_ = static_cast<std::int64_t>(size) - n[k];
      if (n[k] > 0) r[k].mean_ = shift[k] + sum[k] / static_cast<double>(n[k]);
    }
    for (std::size_t i = 0; i < size; ++i)
      for (std::size_t k = 0; k < K; ++k) {
        const double x = c[k][i], d = x - r[k].mean_;
        m2[k] += std::isnan(x) ? 0.0 : d * d;
      }
    for (std::size_t k = 0; k < K; ++k) r[k].m2_ = m2[k];
    return r;
  }
  void merge(const RunningStats& o) {
    nan_count_ += o.nan_count_;
    if (o.n_ == 0) return;
    if (n_ == 0) {
      const auto nan = nan_count_;
      *this = o;
      nan_count_ = nan;
      return;
    }
    const double na = static_cast<double>(n_), nb = static_cast<double>(o.n_);
    const double delta = o.mean_ - mean_;
    const double n = na + nb;
    mean_ += delta * nb / n;
    m2_ += o.m2_ + delta * delta * na * nb / n;
    n_ += o.n_;
  }

  std::int64_t count() const { return n_; }
  std::int64_t nan_count() const { return nan_count_; }
  double mean() const { return n_ > 0 ? mean_ : kNaN; }
  /// Population variance (divide by n).
  double variance() const { return n_ > 0 ? std::max(0.0, m2_ / static_cast<double>(n_)) : kNaN; }
  double std() const { return std::sqrt(variance()); }
  /// Std/Mean; NaN when empty or when |Mean| <= 1e-12 rms (no significant digits).
  double cov() const {
    if (n_ == 0) return kNaN;
    const double rms = std::sqrt(variance() + mean_ * mean_);
    if (!(std::abs(mean_) > 1e-12 * rms)) return kNaN;
    return std() / mean_;
  }

 private:
  std::int64_t n_ = 0, nan_count_ = 0;
  double mean_ = 0.0, m2_ = 0.0;
};

/// One variable's values by block: each block's count, mean and M2, so that a replicate's
/// Mean and Std follow from sums over the blocks it drew. A value with block < 0 is not kept
/// (the bootstrap is off); NaN is left out, as RunningStats does. The intervals:
/// granpipe/block_bootstrap.hpp.
class BlockedMoments {
 public:
  void add(double x, int block) {
    if (block < 0) return;
    if (static_cast<std::size_t>(block) >= blocks_.size())
      blocks_.resize(static_cast<std::size_t>(block) + 1);
    blocks_[static_cast<std::size_t>(block)].add(x);
  }
  /// Adds a set of values accumulated elsewhere (one source's pairs) to a block.
  void add(const RunningStats& values, int block) {
    if (block < 0) return;
    if (static_cast<std::size_t>(block) >= blocks_.size())
      blocks_.resize(static_cast<std::size_t>(block) + 1);
    blocks_[static_cast<std::size_t>(block)].merge(values);
  }
  void merge(const BlockedMoments& o) {
    if (o.blocks_.size() > blocks_.size()) blocks_.resize(o.blocks_.size());
    for (std::size_t b = 0; b < o.blocks_.size(); ++b) blocks_[b].merge(o.blocks_[b]);
  }
  void clear() { blocks_.clear(); }
  const std::vector<RunningStats>& blocks() const { return blocks_; }

 private:
  std::vector<RunningStats> blocks_;
};

/// Median and interquartile range of the three heterogeneity measures (robust beside Mean and
/// Std: a few pairs with a near-zero |abar| do not move them).
struct HeterogeneityQuantiles {
  /// The variables of the joint sample.
  enum Var { kPar = 0, kPerp = 1, kAlign = 2 };
  /// One sample for the three (a value's three measures share its key): one hash test and
  /// one selection a value, not three.
  BasicQuantileSketch<3> sample;
  explicit HeterogeneityQuantiles(std::size_t capacity = QuantileSketch::kUnbounded)
      : sample(capacity) {}
  void add(double p, double n, double a, std::uint64_t key) { sample.add({p, n, a}, key); }
  /// add(p[i], n[i], a[i], key[i]) for i = 0 ... m - 1, in order: the same sample.
  void add_columns(const double* p, const double* n, const double* a, const std::uint64_t* key,
                   std::size_t m) {
    sample.add_columns({p, n, a}, key, m);
  }
  void merge(const HeterogeneityQuantiles& o) { sample.merge(o.sample); }
  void clear() { sample.clear(); }
  /// The 25%, 50% and 75% quantiles of v together (median q[1], interquartile range
  /// q[2] - q[0]).
  std::array<double, 3> quartiles(Var v) const { return sample.quartiles(v); }
  /// Appends `<prefix>par_median`, `par_iqr`, `perp_median`, `perp_iqr`, `align_median`,
  /// `align_iqr`.
  template <class List>
  void report(List& out, const std::string& prefix) const {
    for (const auto& [name, var] : {std::pair{"par", kPar}, {"perp", kPerp}, {"align", kAlign}}) {
      const auto q = quartiles(var);
      out.push_back({prefix + name + "_median", q[1]});
      out.push_back({prefix + name + "_iqr", q[2] - q[0]});
    }
  }
  static std::vector<std::string> names(const std::string& prefix) {
    return {prefix + "par_median", prefix + "par_iqr",      prefix + "perp_median",
            prefix + "perp_iqr",   prefix + "align_median", prefix + "align_iqr"};
  }
};

/// The three heterogeneity measures of a set of local values against one assembly average,
/// accumulated together, and the share of values with negative participation (a . abar < 0,
/// "against the mean"). Undefined values (|abar| = 0, or alignment of a zero value) are
/// counted as NaN by each RunningStats and left out of its mean. The quantiles keep every
/// value (sets of particles or cells); a larger set gives its own HeterogeneityQuantiles a
/// capacity and adds to them directly.
struct HeterogeneityStats {
  RunningStats par, perp, align;
  std::int64_t negative = 0;
  HeterogeneityQuantiles quantiles;
  /// By bootstrap block (values added with a block >= 0): par, perp, align and the
  /// indicator of a negative participation, whose mean is neg_frac.
  BlockedMoments par_blocks, perp_blocks, align_blocks, negative_blocks;

  /// `block`: the value's bootstrap block (BlockBootstrap::block_of), -1 without one.
  template <class A, class B>
  void add(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& abar, int block = -1) {
    push(participation(a, abar), nonconformity(a, abar), alignment(a, abar), block);
  }
  void add(double a, double abar, int block = -1) {
    push(participation(a, abar), nonconformity(a, abar), alignment(a, abar), block);
  }
  /// Adds values computed elsewhere (another normalisation).
  void add_values(double p, double n, double a, int block = -1) { push(p, n, a, block); }
  void merge(const HeterogeneityStats& o) {
    par.merge(o.par);
    perp.merge(o.perp);
    align.merge(o.align);
    negative += o.negative;
    quantiles.merge(o.quantiles);
    par_blocks.merge(o.par_blocks);
    perp_blocks.merge(o.perp_blocks);
    align_blocks.merge(o.align_blocks);
    negative_blocks.merge(o.negative_blocks);
  }
  /// negative / (values with a defined participation); NaN for an empty set.
  double neg_frac() const {
    return par.count() > 0 ? static_cast<double>(negative) / static_cast<double>(par.count())
                           : kNaN;
  }
  /// Appends `<prefix>par_mean`, `par_std`, `perp_mean`, `perp_std`, `align_mean`,
  /// `align_std`, `neg_frac`, then the medians and interquartile ranges
  /// (HeterogeneityQuantiles::report) to a list of frame scalars (the names every measure uses).
  template <class List>
  void report(List& out, const std::string& prefix) const {
    out.push_back({prefix + "par_mean", par.mean()});
    out.push_back({prefix + "par_std", par.std()});
    out.push_back({prefix + "perp_mean", perp.mean()});
    out.push_back({prefix + "perp_std", perp.std()});
    out.push_back({prefix + "align_mean", align.mean()});
    out.push_back({prefix + "align_std", align.std()});
    out.push_back({prefix + "neg_frac", neg_frac()});
    quantiles.report(out, prefix);
  }
  /// The names report() writes, in order (for output declarations).
  static std::vector<std::string> names(const std::string& prefix) {
    std::vector<std::string> n = {prefix + "par_mean", prefix + "par_std",    prefix + "perp_mean",
                                  prefix + "perp_std", prefix + "align_mean", prefix + "align_std",
                                  prefix + "neg_frac"};
    for (auto& q : HeterogeneityQuantiles::names(prefix)) n.push_back(std::move(q));
    return n;
  }

 private:
  void push(double p, double n, double a, int block) {
    par.add(p);
    perp.add(n);
    align.add(a);
    negative += p < 0.0;
    quantiles.add(p, n, a, static_cast<std::uint64_t>(added_++));
    if (block < 0) return;
    par_blocks.add(p, block);
    perp_blocks.add(n, block);
    align_blocks.add(a, block);
    if (!std::isnan(p)) negative_blocks.add(p < 0.0 ? 1.0 : 0.0, block);
  }
  std::int64_t added_ = 0;  // the quantiles' keys: values in the order added
};

/// Fixed-width histogram over [lo, hi) with `bins` bins; values outside go to underflow or
/// overflow (hi itself goes to the last bin, so [lo, hi] is covered); NaN is counted apart.
class Histogram {
 public:
  Histogram(double lo, double hi, int bins) : lo_(lo), hi_(hi), counts_(bins > 0 ? bins : 0) {
    if (!(bins > 0))
      throw InputError("histogram: bins must be >= 1 (got " + std::to_string(bins) + ")");
    if (!(hi > lo)) throw InputError("histogram: hi must exceed lo");
  }
  void add(double x) {
    if (std::isnan(x)) return void(++nan_);
    if (x < lo_) return void(++under_);
    if (x > hi_) return void(++over_);
    auto b =
        static_cast<std::size_t>((x - lo_) / (hi_ - lo_) * static_cast<double>(counts_.size()));
    ++counts_[std::min(b, counts_.size() - 1)];
  }
  const std::vector<std::int64_t>& counts() const { return counts_; }
  double bin_lo(int b) const { return lo_ + (hi_ - lo_) * b / static_cast<double>(counts_.size()); }
  double bin_hi(int b) const { return bin_lo(b + 1); }
  std::int64_t underflow() const { return under_; }
  std::int64_t overflow() const { return over_; }
  std::int64_t nan_count() const { return nan_; }

 private:
  double lo_, hi_;
  std::vector<std::int64_t> counts_;
  std::int64_t under_ = 0, over_ = 0, nan_ = 0;
};

/// Counts of each integer value 0..max_value (values above go to the last entry's overflow).
inline std::vector<std::int64_t> integer_histogram(std::span<const std::int32_t> xs) {
  std::int32_t hi = 0;
  for (auto x : xs) hi = std::max(hi, x);
  std::vector<std::int64_t> counts(static_cast<std::size_t>(hi) + 1, 0);
  for (auto x : xs)
    if (x >= 0) ++counts[static_cast<std::size_t>(x)];
  return counts;
}

/// Quantile q in [0,1] by linear interpolation between order statistics (numpy's default,
/// Hyndman-Fan type 7). NaN values are ignored; an empty set gives NaN.
inline double quantile(std::vector<double> xs, double q) {
  xs.erase(std::remove_if(xs.begin(), xs.end(), [](double x) { return std::isnan(x); }), xs.end());
  return quantile_in_place(xs, q);
}

/// Ranked bins: the values sorted from largest to smallest, cut into `bins` groups of
/// (as nearly as possible) equal count, each with its count, mean and share of the total
/// sum. With `weights`, a value's contribution to the shares is weight x value (e.g. a cell's
/// area times its participation), while ranking and means stay by value. Shares are NaN when
/// the total is 0 (they would be meaningless). NaN values are dropped. `whole_fraction` is
/// the smallest top fraction of the values whose contributions reach the total (NaN when the
/// total is not positive).
struct RankedBins {
  std::vector<std::int64_t> count;
  std::vector<double> mean, share;
  double total = 0.0;
  double whole_fraction = kNaN;
};

inline RankedBins ranked_bins(std::vector<double> xs, int bins,
                              const std::vector<double>* weights = nullptr) {
  if (bins < 1)
    throw InputError("ranked_bins: bins must be >= 1 (got " + std::to_string(bins) + ")");
  if (weights && weights->size() != xs.size())
    throw InputError("ranked_bins: " + std::to_string(weights->size()) + " weights for " +
                     std::to_string(xs.size()) + " values");
  std::vector<std::pair<double, double>> vw;  // (value, contribution)
  vw.reserve(xs.size());
  for (std::size_t k = 0; k < xs.size(); ++k)
    if (!std::isnan(xs[k]) && !(weights && std::isnan((*weights)[k])))
      vw.emplace_back(xs[k], weights ? (*weights)[k] * xs[k] : xs[k]);
  std::sort(vw.begin(), vw.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  RankedBins r;
  const std::size_t n = vw.size();
  // Kahan-compensated total: the shares of nearly cancelling sets keep their digits.
  double total = 0.0, comp = 0.0;
  for (const auto& [v, c] : vw) {
    const double y = c - comp, t = total + y;
    comp = (t - total) - y;
    total = t;
  }
  r.total = total;
  for (int b = 0; b < bins; ++b) {
    const std::size_t lo = n * b / bins, hi = n * (b + 1) / bins;
    double s = 0.0, m = 0.0;
    for (std::size_t k = lo; k < hi; ++k) {
      s += vw[k].second;
      m += vw[k].first;
    }
    r.count.push_back(static_cast<std::int64_t>(hi - lo));
    r.mean.push_back(hi > lo ? m / static_cast<double>(hi - lo) : kNaN);
    r.share.push_back(total != 0.0 ? s / total : kNaN);
  }
  if (total > 0.0) {
    double run = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      run += vw[k].second;
      if (run >= total * (1.0 - 1e-12)) {
        r.whole_fraction = static_cast<double>(k + 1) / static_cast<double>(n);
        break;
      }
    }
  }
  return r;
}

}  // namespace granpipe::stats
