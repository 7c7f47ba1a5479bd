// The least-squares affine fit v = L x + c to particle velocities: the mean field of a frame
// without a deforming cell (MEASURES.md "Kinematics"), shared by the sources (io/) and the
// mean_field measure's diagnostics.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <optional>
#include <span>

#include "granpipe/frame.hpp"
#include "granpipe/ports.hpp"
#include "granpipe/table.hpp"

namespace granpipe {

struct VelocityFit {
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();  ///< top-left d x d block meaningful
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  /// rms |v - (L x + c)| over rms |v - mean v|: 0 for an affine field, 1 when the fit
  /// explains nothing. NaN when the velocities do not vary.
  double relative_residual = std::numeric_limits<double>::quiet_NaN();
};

/// Fits v = L x + c over the particles (positions as stored). nullopt without position and
/// velocity columns, or when the positions do not span the dimension (fewer than d + 1
/// particles, all on a line, ...). Sums are centred in two passes: coordinates 1e8 from the
/// origin would otherwise cancel.
namespace detail {
template <int D>
std::optional<VelocityFit> fit_velocity_gradient(std::span<const double> x,
                                                 std::span<const double> v, std::size_t n) {
  using Vec = Eigen::Matrix<double, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;
  auto xr = [&](std::size_t r) { return Eigen::Map<const Vec>(x.data() + r * D); };
  auto vr = [&](std::size_t r) { return Eigen::Map<const Vec>(v.data() + r * D); };
  Vec xm = Vec::Zero(), vm = Vec::Zero();
  for (std::size_t r = 0; r < n; ++r) {
    xm += xr(r);
    vm += vr(r);
  }
  xm /= static_cast<double>(n);
  vm /= static_cast<double>(n);
  Mat xx = Mat::Zero(), vx = Mat::Zero();
  double vv = 0.0;
  for (std::size_t r = 0; r < n; ++r) {
    const Vec dx = xr(r) - xm, dv = vr(r) - vm;
    xx.noalias() += dx * dx.transpose();
    vx.noalias() += dv * dx.transpose();
    vv += dv.squaredNorm();
  }
  // A singular spread (a line of particles in 2D): the gradient across it is unknowable.
  Eigen::FullPivLU<Mat> lu(xx);
  lu.setThreshold(1e-12);
  if (lu.rank() < D) return std::nullopt;
  const Mat L = vx * lu.inverse();
  VelocityFit fit;
  fit.L.topLeftCorner<D, D>() = L;
  fit.c.head<D>() = vm - L * xm;
  double rr = 0.0;
  for (std::size_t r = 0; r < n; ++r) rr += (vr(r) - vm - L * (xr(r) - xm)).squaredNorm();
  if (vv > 0.0) fit.relative_residual = std::sqrt(rr / vv);
  return fit;
}
}  // namespace detail

/// Fits v = L x + c over the particles (positions as stored). nullopt without position and
/// velocity columns, or when the positions do not span the dimension (fewer than d + 1
/// particles, all on a line, ...). Sums are centred in two passes: coordinates 1e8 from the
/// origin would otherwise cancel.
inline std::optional<VelocityFit> fit_velocity_gradient(const Table& particles, int d) {
  const Column* xc = particles.find(particle_col::kPosition);
  const Column* vc = particles.find(particle_col::kVelocity);
  const std::size_t n = particles.rows();
  if (!xc || !vc || n < static_cast<std::size_t>(d) + 1) return std::nullopt;
  const auto x = xc->values<double>(), v = vc->values<double>();
  return with_dimension(
      d, [&](auto dim) { return detail::fit_velocity_gradient<decltype(dim)::value>(x, v, n); });
}

}  // namespace granpipe
