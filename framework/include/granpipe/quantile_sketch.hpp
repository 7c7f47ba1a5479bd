// Median and quartiles of a set too large to keep whole, from a bounded sample that merges
// exactly: the values whose keys hash lowest (a bottom-k sample).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace granpipe::stats {

/// Quantile q in [0, 1] of values without NaN (Hyndman-Fan type 7, numpy's default), by
/// selecting its two neighbouring order statistics: O(n), and `v` is reordered. NaN for an
/// empty set or a q outside [0, 1].
inline double quantile_in_place(std::vector<double>& v, double q) {
  if (v.empty() || !(q >= 0.0 && q <= 1.0)) return std::numeric_limits<double>::quiet_NaN();
  const double h = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const auto at = v.begin() + static_cast<std::ptrdiff_t>(lo);
  std::nth_element(v.begin(), at, v.end());
  if (lo + 1 >= v.size()) return *at;
  const double next = *std::min_element(at + 1, v.end());  // order statistic lo + 1
  return *at + (h - static_cast<double>(lo)) * (next - *at);
}

namespace detail {
/// For each rank lo[k] (lo[k] + 1 < v.size(), v without NaN): the order statistics lo[k] and
/// lo[k] + 1, the values std::nth_element puts there, from one pass over v (Floyd and
/// Rivest's selection): the values between two order statistics of a strided sample of v
/// that bracket the rank are gathered, about a fifteenth of v, and selected among; a rank its
/// window misses (an unlucky sample) is selected in all of v. About a third of the time of
/// std::nth_element on the whole, whose branches are each a coin toss. v is reordered. The
/// windows' buffer is kept per thread (about 0.8 v.size() doubles for R = 3), not freed.
template <std::size_t R>
std::array<std::array<double, 2>, R> order_statistic_pairs(std::vector<double>& v,
                                                           const std::array<std::size_t, R>& lo) {
  const std::size_t n = v.size();
  constexpr std::size_t m = 256, d = 8;  // the sample's size; its ranks each side of a rank
  std::array<std::array<double, 2>, R> out{};
  const auto in_all = [&v](std::size_t r) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(r), v.end());
    return std::array<double, 2>{
        v[r], *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(r) + 1, v.end())};
  };
  if (n < 16 * m) {
    for (std::size_t k = 0; k < R; ++k) out[k] = in_all(lo[k]);
    return out;
  }
  std::array<double, m> s;
  for (std::size_t j = 0; j < m; ++j) s[j] = v[j * (n / m)];
  std::sort(s.begin(), s.end());
  constexpr double inf = std::numeric_limits<double>::infinity();
  std::array<double, R> low, high;
  for (std::size_t k = 0; k < R; ++k) {
    const std::size_t j = lo[k] * m / n;  // the rank's place in the sample
    low[k] = j >= d ? s[j - d] : -inf;
    high[k] = j + 1 + d < m ? s[j + 1 + d] : inf;
  }
  // Each window expects (2d + 1) n / m values; room for four times that, the slot past it
  // taking the writes of values outside (a branch-free filter).
  const std::size_t cap = 4 * (2 * d + 1) * (n / m);
  thread_local std::vector<double> window;
  window.resize(R * (cap + 1));
  std::array<std::size_t, R> below{}, count{};
  for (const double x : v)
    for (std::size_t k = 0; k < R; ++k) {
      below[k] += x < low[k];
      window[k * (cap + 1) + std::min(count[k], cap)] = x;
      count[k] += static_cast<std::size_t>(x >= low[k]) * static_cast<std::size_t>(x <= high[k]);
    }
  for (std::size_t k = 0; k < R; ++k) {
    if (count[k] > cap || below[k] > lo[k] || lo[k] + 1 >= below[k] + count[k]) {
      out[k] = in_all(lo[k]);
      continue;
    }
    double* w = window.data() + k * (cap + 1);
    const std::size_t r = lo[k] - below[k];
    std::nth_element(w, w + r, w + count[k]);
    out[k] = {w[r], *std::min_element(w + r + 1, w + count[k])};
  }
  return out;
}
}  // namespace detail

/// Quantiles (Hyndman-Fan type 7, numpy's default) of K variables measured together (a pair's
/// participation, non-conformity and alignment), NaN skipped per variable.
///
/// Exact while at most `capacity` keys were added. Beyond, they are the quantiles of the values
/// of the `capacity` keys that hash lowest: a uniform sample chosen by key, so the result
/// depends neither on the order of the values nor on how the set was split and merged (frames
/// over threads give identical bits). A sample of k values puts a quantile within about
/// 0.5/sqrt(k) of its rank (k = 16384: 0.4%). The K variables share one sample (one hash
/// test, one selection): a variable's quantiles are those of its non-NaN values among the
/// sampled keys; a key whose K values are all NaN is not added. Keys must identify the values
/// (a row, a pair); equal keys are kept both. Not thread-safe, not even for concurrent const
/// calls (the samples are cached): one sketch per thread, then merge.
template <int K>
class BasicQuantileSketch {
 public:
  static constexpr std::size_t kUnbounded = std::numeric_limits<std::size_t>::max();
  using Values = std::array<double, K>;

  explicit BasicQuantileSketch(std::size_t capacity = kUnbounded) : capacity_(capacity) {}

  void add(const Values& v, std::uint64_t key) { add_hashed(v, hash(key)); }
  /// The order a key takes in the sample (splitmix64): sketches of values with the same keys
  /// hash each key once and add with add_hashed.
  static std::uint64_t hash(std::uint64_t key) { return mix(key); }
  void add_hashed(const Values& v, std::uint64_t h) {
    if (capacity_ == 0 || all_nan(v)) return;
    ++seen_;
    // Above the largest hash kept at the last prune, a key can no longer be among the
    // capacity lowest (as many lower ones are kept already): most keys stop here.
    if (h > bound_) return;
    items_.push_back({h, v});
    stale_ = true;
    if (capacity_ != kUnbounded && items_.size() >= 2 * capacity_) prune();
  }
  /// add(v_i, keys[i]) for i = 0 ... m - 1 in that order, v_i's K values from the columns
  /// (cols[k][i]): the same sample, bit for bit, without two branches a key. The keys of a
  /// block are hashed and tested against the bound in a loop that only counts; the few that
  /// pass are then added one by one, each tested again, since a prune among them lowers the
  /// bound (those above it would be pruned later: the test keeps the stored items add()'s).
  /// (discrete_metric at paper size: 53.8-54.3 ms a frame adding one key at a time, 51.9-53.1
  /// ms with this.)
  void add_columns(const std::array<const double*, K>& cols, const std::uint64_t* keys,
                   std::size_t m) {
    if (capacity_ == 0) return;
    constexpr std::size_t kBlock = 256;
    std::array<std::uint64_t, kBlock> h;
    std::array<std::uint32_t, kBlock> pick;
    for (std::size_t first = 0; first < m; first += kBlock) {
      const std::size_t len = std::min(kBlock, m - first);
      const std::uint64_t bound = bound_;
      std::size_t picked = 0;
      std::int64_t seen = 0;
      for (std::size_t i = 0; i < len; ++i) {
        bool any = false;  // a value not NaN: all_nan's test, branch-free
        for (int k = 0; k < K; ++k)
          any |= !std::isnan(cols[static_cast<std::size_t>(k)][first + i]);
        h[i] = mix(keys[first + i]);
        seen += any;
        pick[picked] = static_cast<std::uint32_t>(i);
        picked += any & (h[i] <= bound);
      }
      seen_ += seen;
      for (std::size_t p = 0; p < picked; ++p) {
        const std::size_t i = pick[p];
        if (h[i] > bound_) continue;
        Values v;
        for (int k = 0; k < K; ++k)
          v[static_cast<std::size_t>(k)] = cols[static_cast<std::size_t>(k)][first + i];
        items_.push_back({h[i], v});
        stale_ = true;
        if (capacity_ != kUnbounded && items_.size() >= 2 * capacity_) prune();
      }
    }
  }
  void merge(const BasicQuantileSketch& o) {
    seen_ += o.seen_;
    for (const auto& item : o.items_)
      if (item.hash <= bound_) items_.push_back(item);
    stale_ = true;
    if (capacity_ != kUnbounded && items_.size() >= 2 * capacity_) prune();
  }
  /// Empties the sketch and keeps its memory (a measure reuses its sketches frame after frame
  /// rather than fault in fresh pages for each).
  void clear() {
    seen_ = 0;
    bound_ = std::numeric_limits<std::uint64_t>::max();
    items_.clear();
    stale_ = true;
  }
  /// Keys added (all-NaN ones left out).
  std::int64_t count() const { return seen_; }
  /// True while every key added is in the sample.
  bool exact() const {
    return capacity_ == kUnbounded || seen_ <= static_cast<std::int64_t>(capacity_);
  }
  /// q in [0, 1] of variable `var`; NaN when it has no value. Each quantile selects its two
  /// neighbouring order statistics from the sample (O(k), not a sort); the sample is gathered
  /// once until the next add or merge.
  double quantile(double q, int var = 0) const { return quantile_in_place(sample(var), q); }
  double median(int var = 0) const { return quantile(0.5, var); }
  /// Interquartile range: quantile(0.75) - quantile(0.25).
  double iqr(int var = 0) const { return quantile(0.75, var) - quantile(0.25, var); }
  /// quantile(0.25), quantile(0.5), quantile(0.75) at once, the same values: the quartiles
  /// are selected within the two sides the median's selection leaves (two selections' work,
  /// not three).
  std::array<double, 3> quartiles(int var = 0) const {
    std::vector<double>& v = sample(var);
    if (v.size() < 8)  // the sides are too short to hold a quartile's two order statistics
      return {quantile_in_place(v, 0.25), quantile_in_place(v, 0.5), quantile_in_place(v, 0.75)};
    if (v.size() >= 4096) {  // a large sample: the six order statistics from one pass
      std::array<double, 3> h;
      std::array<std::size_t, 3> lo;
      for (int k = 0; k < 3; ++k) {
        h[k] = 0.25 * (k + 1) * static_cast<double>(v.size() - 1);
        lo[k] = static_cast<std::size_t>(std::floor(h[k]));
      }
      const auto st = detail::order_statistic_pairs<3>(v, lo);
      std::array<double, 3> q;
      for (int k = 0; k < 3; ++k)
        q[k] = st[k][0] + (h[k] - static_cast<double>(lo[k])) * (st[k][1] - st[k][0]);
      return q;
    }
    // Type 7 from order statistics lo and lo + 1, both within [first, last): the elements
    // before first are all below them and those from last on all above.
    const auto between = [&v](std::size_t first, std::size_t last, double q) {
      const double h = q * static_cast<double>(v.size() - 1);
      const auto lo = static_cast<std::size_t>(std::floor(h));
      const auto at = v.begin() + static_cast<std::ptrdiff_t>(lo);
      const auto end = v.begin() + static_cast<std::ptrdiff_t>(last);
      std::nth_element(v.begin() + static_cast<std::ptrdiff_t>(first), at, end);
      return *at + (h - static_cast<double>(lo)) * (*std::min_element(at + 1, end) - *at);
    };
    const std::size_t n = v.size(),
                      mid = static_cast<std::size_t>(0.5 * static_cast<double>(n - 1));
    const double q50 = between(0, n, 0.5);
    // Now [0, mid) <= v[mid] <= (mid, n). From 8 values on, the lower quartile's order
    // statistics lie below mid and the upper's above it.
    return {between(0, mid, 0.25), q50, between(mid + 1, n, 0.75)};
  }

 private:
  struct Item {
    std::uint64_t hash;
    Values values;
  };
  static bool all_nan(const Values& v) {
    for (const double x : v)
      if (!std::isnan(x)) return false;
    return true;
  }
  /// splitmix64: sequential keys (rows 0, 1, 2, ...) hash to a uniform order.
  static std::uint64_t mix(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }
  /// The capacity-th lowest hash of the items. Hashes are uniform, so a histogram of their
  /// top 12 bits finds the bucket that holds it in one pass; the selection then runs on
  /// that bucket's few hashes alone (an nth_element over all of them took three passes
  /// with a mispredicted branch per element). Any distribution gives the same answer.
  std::uint64_t threshold() const {
    constexpr int kShift = 52;  // 4096 buckets
    std::array<std::uint32_t, (std::size_t{1} << (64 - kShift))> count{};
    for (const auto& item : items_) ++count[item.hash >> kShift];
    std::size_t below = 0, bucket = 0;
    while (below + count[bucket] < capacity_) below += count[bucket++];
    hashes_.clear();
    for (const auto& item : items_)
      if ((item.hash >> kShift) == bucket) hashes_.push_back(item.hash);
    const auto nth = hashes_.begin() + static_cast<std::ptrdiff_t>(capacity_ - 1 - below);
    std::nth_element(hashes_.begin(), nth, hashes_.end());
    return *nth;
  }
  /// Keeps the capacity lowest-hash items: the same set whatever the arrival order (among
  /// equal hashes at the threshold, the first ones).
  void prune() {
    if (capacity_ == 0) {  // keeps nothing
      items_.clear();
      return;
    }
    const std::uint64_t t = threshold();
    std::size_t below = 0;
    for (const auto& item : items_) below += item.hash < t;
    std::size_t ties = capacity_ - below, kept = 0;
    for (const auto& item : items_)
      if (item.hash < t || (item.hash == t && ties > 0 && ties--)) items_[kept++] = item;
    items_.resize(kept);
    bound_ = t;
  }
  /// Variable var's non-NaN values among the sample's keys, in no particular order
  /// (quantile() reorders them).
  std::vector<double>& sample(int var) const {
    if (stale_) {
      std::size_t n = items_.size();
      std::uint64_t t = std::numeric_limits<std::uint64_t>::max();
      if (capacity_ != kUnbounded && n > capacity_) {
        t = threshold();
        n = capacity_;
      }
      std::size_t ties = n;  // n items with hash <= t: among those at t, the first ones
      for (const auto& item : items_) ties -= item.hash < t;
      for (auto& s : samples_) s.clear();
      for (const auto& item : items_) {
        if (!(item.hash < t || (item.hash == t && ties > 0 && ties--))) continue;
        for (int k = 0; k < K; ++k)
          if (!std::isnan(item.values[k])) samples_[k].push_back(item.values[k]);
      }
      stale_ = false;
    }
    return samples_[static_cast<std::size_t>(var)];
  }

  std::size_t capacity_;
  std::int64_t seen_ = 0;
  /// Hashes above it are not kept: the largest hash kept at the last prune.
  std::uint64_t bound_ = std::numeric_limits<std::uint64_t>::max();
  std::vector<Item> items_;
  mutable std::vector<std::uint64_t> hashes_;           // threshold()'s scratch
  mutable std::array<std::vector<double>, K> samples_;  // cache of sample(); stale_: to redo
  mutable bool stale_ = true;
};

/// One variable: quantiles of the values added, NaN skipped.
class QuantileSketch : public BasicQuantileSketch<1> {
 public:
  using BasicQuantileSketch<1>::BasicQuantileSketch;
  using BasicQuantileSketch<1>::add;
  using BasicQuantileSketch<1>::add_hashed;
  void add(double v, std::uint64_t key) { add_hashed(Values{v}, hash(key)); }
  void add_hashed(double v, std::uint64_t h) { add_hashed(Values{v}, h); }
};

}  // namespace granpipe::stats
