// Rows ordered along a Z-order (Morton) curve through the cell: rows near in space come near
// in the order, so work done on consecutive rows in batches touches one compact patch.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "granpipe/cell.hpp"

namespace granpipe {

/// `rows` (rows of a D-component position column `x`) reordered along the Morton curve of
/// their fractional coordinates in `cell`: wrapped into [0, 1) along periodic axes, scaled to
/// the rows' own extent along walled ones. Equal codes keep row order, so the order is a
/// function of the positions alone. O(n log n); a non-finite coordinate sorts as 0.
template <int D>
std::vector<std::size_t> morton_order(std::span<const double> x, const Cell& cell,
                                      std::vector<std::size_t> rows) {
  using V = Eigen::Matrix<double, D, 1>;
  constexpr int kBits = 62 / D;  // per axis: the code fits 64 bits
  const double cells = std::ldexp(1.0, kBits);
  std::vector<V> f(rows.size());
  V lo = V::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const V p = Eigen::Map<const V>(x.data() + rows[k] * D) - cell.origin().template head<D>();
    f[k] = cell.h_inverse().template topLeftCorner<D, D>() * p;
    for (int a = 0; a < D; ++a) {
      if (cell.periodic(a)) f[k][a] -= std::floor(f[k][a]);
      if (std::isfinite(f[k][a])) {
        lo[a] = std::min(lo[a], f[k][a]);
        hi[a] = std::max(hi[a], f[k][a]);
      }
    }
  }
  std::vector<std::pair<std::uint64_t, std::size_t>> keyed(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    std::uint64_t code = 0;
    for (int a = 0; a < D; ++a) {
      double u = f[k][a];
      if (!cell.periodic(a)) u = hi[a] > lo[a] ? (u - lo[a]) / (hi[a] - lo[a]) : 0.0;
      const double scaled = std::isfinite(u) ? std::clamp(u * cells, 0.0, cells - 1.0) : 0.0;
      const auto q = static_cast<std::uint64_t>(scaled);
      for (int b = 0; b < kBits; ++b) code |= ((q >> b) & 1u) << (b * D + a);
    }
    keyed[k] = {code, rows[k]};
  }
  std::sort(keyed.begin(), keyed.end());
  for (std::size_t k = 0; k < rows.size(); ++k) rows[k] = keyed[k].second;
  return rows;
}

}  // namespace granpipe
