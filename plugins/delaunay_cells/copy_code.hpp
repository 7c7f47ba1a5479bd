#pragma once
// A periodic image copy of a particle, packed into the 64-bit info of its triangulation vertex.

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>

namespace granpipe::plugins {

/// A copy of a particle, as its vertex's info: the index a into the triangulated rows in the
/// high bits, then each axis's image m offset by 8 in 4 bits, the first axis highest (m in
/// [-8, 7]; delaunay_cells copies at most 4 cells out). So the codes order as the (a, m)
/// tuples lexicographically, the order that picks each periodic class's representative, and
/// a simplex is checked from its vertices alone, without tables of the copies read in the
/// vertices' random order (with them: 754-780 against 702-722 ms at 10^5 spheres, 1.86-1.94
/// against 1.67-1.69 s at 10^6 disks, bench/README.md).
template <int D>
struct CopyCode {
  using IV = Eigen::Matrix<int, D, 1>;
  static constexpr int kBits = 4 * D;
  static constexpr std::uint64_t kOriginal = D == 2 ? 0x88 : 0x888;  // image 0
  static std::uint64_t encode(std::size_t a, const IV& m) {
    std::uint64_t c = static_cast<std::uint64_t>(a);
    for (int q = 0; q < D; ++q) c = (c << 4) | static_cast<std::uint64_t>(m[q] + 8);
    return c;
  }
  static std::size_t row(std::uint64_t c) { return static_cast<std::size_t>(c >> kBits); }
  static IV image(std::uint64_t c) {
    IV m;
    for (int q = D - 1; q >= 0; --q, c >>= 4) m[q] = static_cast<int>(c & 0xF) - 8;
    return m;
  }
  static bool original(std::uint64_t c) {
    return (c & ((std::uint64_t{1} << kBits) - 1)) == kOriginal;
  }
};

}  // namespace granpipe::plugins
