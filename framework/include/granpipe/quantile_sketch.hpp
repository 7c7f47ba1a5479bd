// Median and quartiles of a set too large to keep whole, from a bounded sample that merges
// exactly: the values whose keys hash lowest (a bottom-k sample).
#pragma once

#include <algorithm>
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

/// Quantiles (Hyndman-Fan type 7, numpy's default) of the values added, NaN skipped.
///
/// Exact while at most `capacity` values were added. Beyond, they are the quantiles of the
/// `capacity` values whose keys hash lowest: a uniform sample chosen by key, so the result
/// depends neither on the order of the values nor on how the set was split and merged (frames
/// over threads give identical bits). A sample of k values puts a quantile within about
/// 0.5/sqrt(k) of its rank (k = 16384: 0.4%). Keys must identify the values (a row, a pair);
/// equal keys are kept both. Not thread-safe, not even for concurrent const calls (the
/// sample's values are cached): one sketch per thread, then merge.
class QuantileSketch {
 public:
  static constexpr std::size_t kUnbounded = std::numeric_limits<std::size_t>::max();

  explicit QuantileSketch(std::size_t capacity = kUnbounded) : capacity_(capacity) {}

  void add(double v, std::uint64_t key) { add_hashed(v, hash(key)); }
  /// The order a key takes in the sample (splitmix64): sketches of values with the same keys
  /// hash each key once and add with add_hashed.
  static std::uint64_t hash(std::uint64_t key) { return mix(key); }
  void add_hashed(double v, std::uint64_t h) {
    if (std::isnan(v) || capacity_ == 0) return;
    ++seen_;
    // Above the largest hash kept at the last prune, a value can no longer be among the
    // capacity lowest (as many lower ones are kept already): most values stop here.
    if (h > bound_) return;
    items_.emplace_back(h, v);
    sample_.clear();
    if (capacity_ != kUnbounded && items_.size() >= 2 * capacity_) prune();
  }
  void merge(const QuantileSketch& o) {
    seen_ += o.seen_;
    for (const auto& item : o.items_)
      if (item.first <= bound_) items_.push_back(item);
    sample_.clear();
    if (capacity_ != kUnbounded && items_.size() >= 2 * capacity_) prune();
  }
  /// Empties the sketch and keeps its memory (a measure reuses its sketches frame after frame
  /// rather than fault in fresh pages for each).
  void clear() {
    seen_ = 0;
    bound_ = std::numeric_limits<std::uint64_t>::max();
    items_.clear();
    sample_.clear();
  }
  /// Values added (NaN left out).
  std::int64_t count() const { return seen_; }
  /// True while every value added is in the sample.
  bool exact() const {
    return capacity_ == kUnbounded || seen_ <= static_cast<std::int64_t>(capacity_);
  }
  /// q in [0, 1]; NaN for an empty set. Each quantile selects its two neighbouring order
  /// statistics from the sample (O(k), not a sort); the sample is gathered once until the
  /// next add or merge.
  double quantile(double q) const { return quantile_in_place(sample(), q); }
  double median() const { return quantile(0.5); }
  /// Interquartile range: quantile(0.75) - quantile(0.25).
  double iqr() const { return quantile(0.75) - quantile(0.25); }

 private:
  /// splitmix64: sequential keys (rows 0, 1, 2, ...) hash to a uniform order.
  static std::uint64_t mix(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }
  /// Keeps the capacity lowest (hash, value) pairs: the same set whatever the arrival order.
  void prune() {
    std::nth_element(items_.begin(), items_.begin() + static_cast<std::ptrdiff_t>(capacity_),
                     items_.end());
    items_.resize(capacity_);
    if (!items_.empty()) bound_ = std::max_element(items_.begin(), items_.end())->first;
  }
  /// The sample's values, in no particular order (quantile() reorders them): those of the
  /// capacity lowest hashes.
  std::vector<double>& sample() const {
    if (!sample_.empty() || items_.empty()) return sample_;
    std::vector<std::pair<std::uint64_t, double>> s = items_;
    if (capacity_ != kUnbounded && s.size() > capacity_) {
      std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(capacity_), s.end());
      s.resize(capacity_);
    }
    sample_.resize(s.size());
    for (std::size_t k = 0; k < s.size(); ++k) sample_[k] = s[k].second;
    return sample_;
  }

  std::size_t capacity_;
  std::int64_t seen_ = 0;
  /// Hashes above it are not kept: the largest hash kept at the last prune.
  std::uint64_t bound_ = std::numeric_limits<std::uint64_t>::max();
  std::vector<std::pair<std::uint64_t, double>> items_;  // (hashed key, value)
  mutable std::vector<double> sample_;                   // cache of sample(); empty: stale
};

}  // namespace granpipe::stats
