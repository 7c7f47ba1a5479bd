// A read-only view of a particle graph table: the `graph` output of the coordination measure
// (or any edge table of that schema), with the branch vectors that cross periodic images.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "granpipe/cell.hpp"
#include "granpipe/error.hpp"
#include "granpipe/table.hpp"

namespace granpipe {

/// Edge rows sorted by `src` (CSR order), columns `src`, `dst` (particle rows), `shift`
/// (int32 x d: the neighbour is at x_dst + h shift) and, when present, `contact` (the row in
/// the frame's contact table). Each undirected contact appears as two directed edges.
class GraphView {
 public:
  /// @throws InputError when an edge names a row outside [0, particles) or the rows are not
  /// sorted by src: the message names the edge row.
  GraphView(const Table& edges, std::size_t particles)
      : src_(edges.column("src").values<std::int64_t>()),
        dst_(edges.column("dst").values<std::int64_t>()),
        shift_(edges.column("shift").values<std::int32_t>()),
        sc_(edges.column("shift").components()),
        offsets_(particles + 1, 0) {
    if (const Column* c = edges.find("contact")) contact_ = c->values<std::int64_t>();
    const auto n = static_cast<std::int64_t>(particles);
    for (std::size_t e = 0; e < src_.size(); ++e) {
      if (src_[e] < 0 || src_[e] >= n || dst_[e] < 0 || dst_[e] >= n)
        throw InputError("graph: edge " + std::to_string(e) + " names particle row " +
                         std::to_string(src_[e] < 0 || src_[e] >= n ? src_[e] : dst_[e]) +
                         ", the frame has " + std::to_string(n));
      if (e > 0 && src_[e] < src_[e - 1])
        throw InputError("graph: edge " + std::to_string(e) +
                         " is out of order (edges must be sorted by src)");
      ++offsets_[static_cast<std::size_t>(src_[e]) + 1];
    }
    for (std::size_t k = 0; k < particles; ++k) offsets_[k + 1] += offsets_[k];
  }

  std::size_t vertices() const { return offsets_.size() - 1; }
  std::size_t edges() const { return src_.size(); }
  /// Edge rows [begin(k), end(k)) leave particle k; their count is its degree in the graph.
  std::int64_t begin(std::size_t k) const { return offsets_[k]; }
  std::int64_t end(std::size_t k) const { return offsets_[k + 1]; }
  int degree(std::size_t k) const { return static_cast<int>(offsets_[k + 1] - offsets_[k]); }
  std::int64_t src(std::int64_t e) const { return src_[e]; }
  std::int64_t dst(std::int64_t e) const { return dst_[e]; }
  /// The contact row of edge e. @throws InputError when the table has no `contact` column.
  std::int64_t contact(std::int64_t e) const {
    if (contact_.size() != src_.size())
      throw InputError("graph: the edge table has no 'contact' column");
    return contact_[e];
  }

  template <int D>
  Eigen::Matrix<int, D, 1> shift(std::int64_t e) const {
    Eigen::Matrix<int, D, 1> s = Eigen::Matrix<int, D, 1>::Zero();
    for (int q = 0; q < D && q < sc_; ++q) s[q] = shift_[e * sc_ + q];
    return s;
  }

  /// The branch vector of edge e, from its src to the image of dst it touches:
  /// x_dst + h shift - x_src, with x the rows of a d-component position column.
  template <int D>
  Eigen::Matrix<double, D, 1> branch(std::int64_t e, std::span<const double> x,
                                     const Cell& cell) const {
    using V = Eigen::Matrix<double, D, 1>;
    const V a = Eigen::Map<const V>(x.data() + src_[e] * D);
    const V b = Eigen::Map<const V>(x.data() + dst_[e] * D);
    return (b - a) + cell.h().topLeftCorner<D, D>() * shift<D>(e).template cast<double>();
  }

 private:
  std::span<const std::int64_t> src_, dst_, contact_;
  std::span<const std::int32_t> shift_;
  int sc_;
  std::vector<std::int64_t> offsets_;
};

}  // namespace granpipe
