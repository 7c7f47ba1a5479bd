// The periodic simulation cell, 2D or 3D, orthogonal or triclinic.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "granpipe/error.hpp"

namespace granpipe {

namespace detail {
/// An image count as an int: saturated at +-(2^31 - 1) and NaN as 0. Counts beyond int's
/// range (a position or separation 2^31 cells out) are meaningless either way, but a cast
/// of them is undefined behaviour, and negating INT_MIN too.
inline int image_count(double x) {
  constexpr double lim = 2147483647.0;
  return std::isnan(x) ? 0 : static_cast<int>(std::clamp(x, -lim, lim));
}
}  // namespace detail

/// A parallelepiped cell x = origin + h s, s in [0,1)^d, with the cell vectors as the columns
/// of h (h is upper or lower triangular or general; only invertibility is required).
///
/// Conventions: an image shift n (integers, one per axis) displaces a point by h n. Axes
/// that are not periodic never wrap and always have shift 0. In 2D only the top-left 2x2
/// block of h and the first two components of origin are used; the rest is ignored.
/// Thread-safe for concurrent const use.
class Cell {
 public:
  template <class>
  friend struct AbiLayout;  // abi_layout.hpp reads the member offsets
  using Mat = Eigen::Matrix3d;
  using Vec = Eigen::Vector3d;

  Cell() = default;
  /// @throws InputError if dim is not 2 or 3 or h is singular.
  Cell(int dim, const Mat& h, const Vec& origin, std::array<bool, 3> periodic)
      : dim_(dim), h_(h), origin_(origin), periodic_(periodic) {
    if (dim != 2 && dim != 3)
      throw InputError("cell: dimension must be 2 or 3 (got " + std::to_string(dim) + ")");
    if (dim == 2) {
      h_.row(2).setZero();
      h_.col(2).setZero();
      h_(2, 2) = 1.0;
      origin_[2] = 0.0;
      periodic_[2] = false;
    }
    const double det = h_.determinant();
    if (!(std::abs(det) > 0.0) || !std::isfinite(det))
      throw InputError("cell: cell matrix is singular or not finite (det = " + std::to_string(det) +
                       ")");
    hinv_ = h_.inverse();
  }

  /// An orthogonal box [lo, hi) on each axis.
  static Cell orthogonal(int dim, const Vec& lo, const Vec& hi, std::array<bool, 3> periodic) {
    Mat h = Mat::Zero();
    for (int a = 0; a < 3; ++a) h(a, a) = hi[a] - lo[a];
    if (dim == 2) h(2, 2) = 1.0;
    return Cell(dim, h, lo, periodic);
  }

  int dim() const { return dim_; }
  const Mat& h() const { return h_; }
  const Mat& h_inverse() const { return hinv_; }
  const Vec& origin() const { return origin_; }
  bool periodic(int axis) const { return periodic_[axis]; }
  const std::array<bool, 3>& periodic_flags() const { return periodic_; }

  /// True when h has no off-diagonal terms within the first dim axes.
  bool is_orthogonal() const {
    for (int p = 0; p < dim_; ++p)
      for (int q = 0; q < dim_; ++q)
        if (p != q && h_(p, q) != 0.0) return false;
    return true;
  }

  /// Area (2D) or volume (3D) of the cell; always positive.
  double volume() const { return std::abs(h_.topLeftCorner(dim_, dim_).determinant()); }

  /// Fractional coordinates s = h^-1 (x - origin).
  template <int D>
  Eigen::Matrix<double, D, 1> fractional(const Eigen::Matrix<double, D, 1>& x) const {
    return hinv_.topLeftCorner<D, D>() * (x - origin_.head<D>());
  }

  /// Wraps x into the cell along periodic axes; returns the shift n with x_in = x - h n,
  /// i.e. the original point is the wrapped one seen through image n.
  template <int D>
  Eigen::Matrix<int, D, 1> wrap(Eigen::Matrix<double, D, 1>& x) const {
    Eigen::Matrix<double, D, 1> s = fractional<D>(x);
    Eigen::Matrix<int, D, 1> n = Eigen::Matrix<int, D, 1>::Zero();
    for (int a = 0; a < D; ++a)
      if (periodic_[a]) n[a] = detail::image_count(std::floor(s[a]));
    x -= h_.topLeftCorner<D, D>() * n.template cast<double>();
    return n;
  }

  /// Minimum-image separation: replaces dx by dx + h n with the fractional components of the
  /// result in [-1/2, 1/2] on periodic axes, and returns n. For strongly sheared triclinic
  /// cells this is the fractional-coordinate minimum image (as in LAMMPS), which can differ
  /// from the true shortest vector; callers that need the shortest one search neighbours.
  template <int D>
  Eigen::Matrix<int, D, 1> min_image(Eigen::Matrix<double, D, 1>& dx) const {
    Eigen::Matrix<double, D, 1> s = hinv_.topLeftCorner<D, D>() * dx;
    Eigen::Matrix<int, D, 1> n = Eigen::Matrix<int, D, 1>::Zero();
    for (int a = 0; a < D; ++a)
      if (periodic_[a]) n[a] = -detail::image_count(std::nearbyint(s[a]));
    dx += h_.topLeftCorner<D, D>() * n.template cast<double>();
    return n;
  }

  /// The integer matrix M (det ±1) for which `h M` is the basis of this cell's lattice
  /// nearest to `reference`'s. Two cells related so (h' = h M) are one periodic space in two
  /// bases: LAMMPS's tilt flip (xy -> xy - Lx) is such a change. A rate or displacement that
  /// differences two cells must take both in one basis first, or a flip reads as a jump of a
  /// whole cell vector. Only periodic axes are recombined; M is the identity when no unimodular
  /// M comes nearer (cells that deformed by more than half a cell vector).
  Eigen::Matrix3i basis_change_towards(const Cell& reference) const {
    Eigen::Matrix3i m = Eigen::Matrix3i::Identity();
    const Mat t = hinv_ * reference.h();  // h t = h_ref: t is integer iff the lattices agree
    for (int p = 0; p < dim_; ++p)
      for (int q = 0; q < dim_; ++q)
        if (p != q && periodic_[p] && periodic_[q] && reference.periodic(p) &&
            reference.periodic(q))
          m(p, q) = detail::image_count(std::nearbyint(t(p, q)));
    for (int p = 0; p < dim_; ++p)
      if (periodic_[p] && reference.periodic(p))
        m(p, p) = detail::image_count(std::nearbyint(t(p, p)));
    const int det =
        static_cast<int>(std::lround(m.topLeftCorner(dim_, dim_).cast<double>().determinant()));
    if (det != 1 && det != -1) return Eigen::Matrix3i::Identity();
    return m;
  }

  /// This cell in the basis nearest to `reference`'s (see basis_change_towards): the same
  /// periodic space, with the same origin.
  Cell in_basis_of(const Cell& reference) const {
    const Eigen::Matrix3i m = basis_change_towards(reference);
    if (m == Eigen::Matrix3i::Identity()) return *this;
    return Cell(dim_, h_ * m.cast<double>(), origin_, periodic_);
  }

  /// The point x seen through image n: x + h n.
  template <int D>
  Eigen::Matrix<double, D, 1> unwrap(const Eigen::Matrix<double, D, 1>& x,
                                     const Eigen::Matrix<int, D, 1>& n) const {
    return x + h_.topLeftCorner<D, D>() * n.template cast<double>();
  }

 private:
  int dim_ = 3;
  Mat h_ = Mat::Identity();
  Mat hinv_ = Mat::Identity();
  Vec origin_ = Vec::Zero();
  std::array<bool, 3> periodic_{true, true, true};
};

}  // namespace granpipe
