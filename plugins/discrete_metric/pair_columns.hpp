// The pairs of one chunk of sources at one rho, gathered while the batched BFS runs and
// evaluated afterwards column by column (evaluate_pairs): a pair's arithmetic (its minimum
// image, two square roots and three divisions) then runs in a loop the compiler vectorises,
// where pair by pair each waited on the last division's latency.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace granpipe::plugins {

template <int D>
struct PairColumns {
  /// Per axis: the raw separation x_t - x_s (before its minimum image) and both velocities.
  std::array<std::vector<double>, D> l, vt, vs;
  std::vector<std::uint64_t> key;  ///< min(s, t) n + max(s, t): the medians' sample key
  /// The pair's owner for the bootstrap: its index among the sources, or none (the max).
  std::vector<std::uint32_t> source;
  std::size_t size = 0;

  /// Room for k more pairs (the columns only grow: they are kept from chunk to chunk).
  void reserve_more(std::size_t k) {
    if (size + k <= key.size()) return;
    const std::size_t c = std::max(size + k, 2 * key.size());
    for (int a = 0; a < D; ++a) {
      l[a].resize(c);
      vt[a].resize(c);
      vs[a].resize(c);
    }
    key.resize(c);
    source.resize(c);
  }
  /// After reserve_more: the pair (s, t), s the si-th source.
  void push(const double* x, const double* v, std::size_t s, std::size_t t, std::uint64_t k,
            std::size_t si) {
    for (int a = 0; a < D; ++a) {
      l[a][size] = x[t * D + a] - x[s * D + a];
      vt[a][size] = v[t * D + a];
      vs[a][size] = v[s * D + a];
    }
    key[size] = k;
    source[size] = static_cast<std::uint32_t>(si);
    ++size;
  }
  void clear() { size = 0; }
};

}  // namespace granpipe::plugins
