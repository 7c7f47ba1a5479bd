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

namespace detail {
/// The fit over n particles' positions x and velocities v (D per row). One pass: the sums are
/// of offsets from the first particle, so that coordinates 1e8 from the origin do not
/// cancel (an offset between two points of the cloud loses nothing to their distance from
/// the origin, and the mean offset is within the cloud's size). The residual, on request, is
/// a second pass.
template <int D>
std::optional<VelocityFit> fit_velocity_gradient(std::span<const double> x,
                                                 std::span<const double> v, std::size_t n,
                                                 bool residual) {
  using Vec = Eigen::Matrix<double, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;
  auto xr = [&](std::size_t r) { return Eigen::Map<const Vec>(x.data() + r * D); };
  auto vr = [&](std::size_t r) { return Eigen::Map<const Vec>(v.data() + r * D); };
  const Vec x0 = xr(0), v0 = vr(0);
  Vec sx = Vec::Zero(), sv = Vec::Zero();
  Mat sxx = Mat::Zero(), svx = Mat::Zero();
  double svv = 0.0;
  for (std::size_t r = 0; r < n; ++r) {
    const Vec dx = xr(r) - x0, dv = vr(r) - v0;
    sx += dx;
    sv += dv;
    sxx.noalias() += dx * dx.transpose();
    svx.noalias() += dv * dx.transpose();
    svv += dv.squaredNorm();
  }
  const double count = static_cast<double>(n);
  const Vec mx = sx / count, mv = sv / count;  // means, as offsets
  const Mat xx = sxx - count * mx * mx.transpose(), vx = svx - count * mv * mx.transpose();
  const double vv = svv - count * mv.squaredNorm();
  // A singular spread (a line of particles in 2D): the gradient across it is unknowable.
  Eigen::FullPivLU<Mat> lu(xx);
  lu.setThreshold(1e-12);
  if (lu.rank() < D) return std::nullopt;
  const Mat L = vx * lu.inverse();
  const Vec xm = x0 + mx, vm = v0 + mv;
  VelocityFit fit;
  fit.L.topLeftCorner<D, D>() = L;
  fit.c.head<D>() = vm - L * xm;
  if (!residual) return fit;
  // Summed, not taken from the sums above: for a nearly affine field those cancel to noise.
  double rr = 0.0;
  for (std::size_t r = 0; r < n; ++r) rr += (vr(r) - v0 - mv - L * (xr(r) - x0 - mx)).squaredNorm();
  if (vv > 0.0) fit.relative_residual = std::sqrt(rr / vv);
  return fit;
}
}  // namespace detail

/// Fits v = L x + c over the particles (positions as stored). nullopt without position and
/// velocity columns, or when the positions do not span the dimension (fewer than d + 1
/// particles, all on a line, ...). `residual` false: relative_residual is not computed (NaN),
/// which saves a pass over the particles.
inline std::optional<VelocityFit> fit_velocity_gradient(const Table& particles, int d,
                                                        bool residual = true) {
  const Column* xc = particles.find(particle_col::kPosition);
  const Column* vc = particles.find(particle_col::kVelocity);
  const std::size_t n = particles.rows();
  if (!xc || !vc || n < static_cast<std::size_t>(d) + 1) return std::nullopt;
  const auto x = xc->values<double>(), v = vc->values<double>();
  return with_dimension(d, [&](auto dim) {
    return detail::fit_velocity_gradient<decltype(dim)::value>(x, v, n, residual);
  });
}

}  // namespace granpipe
