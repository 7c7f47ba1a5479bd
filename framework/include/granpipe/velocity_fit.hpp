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
/// The fit's sums over rows of D positions x and D velocities v. They are of offsets from
/// the first row, so that coordinates 1e8 from the origin do not cancel (an offset between
/// two points of the cloud loses nothing to their distance from the origin, and the mean
/// offset is within the cloud's size). A reader may fill them its own way (io/'s AVX-512
/// sums) and take fit() from them.
template <int D>
struct VelocityFitSums {
  using Vec = Eigen::Matrix<double, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;
  Vec x0 = Vec::Zero(), v0 = Vec::Zero();  ///< the first row's
  Vec sx = Vec::Zero(), sv = Vec::Zero();
  Mat sxx = Mat::Zero(), svx = Mat::Zero();
  double svv = 0.0;
  std::size_t n = 0;

  /// The sums over n rows, in one pass.
  static VelocityFitSums of(const double* x, const double* v, std::size_t n) {
    VelocityFitSums s;
    s.n = n;
    if (!n) return s;
    s.x0 = Eigen::Map<const Vec>(x);
    s.v0 = Eigen::Map<const Vec>(v);
    for (std::size_t r = 0; r < n; ++r) {
      const Vec dx = Eigen::Map<const Vec>(x + r * D) - s.x0;
      const Vec dv = Eigen::Map<const Vec>(v + r * D) - s.v0;
      s.sx += dx;
      s.sv += dv;
      s.sxx.noalias() += dx * dx.transpose();
      s.svx.noalias() += dv * dx.transpose();
      s.svv += dv.squaredNorm();
    }
    return s;
  }

  /// The fit (without its residual); nullopt when the positions do not span D dimensions.
  std::optional<VelocityFit> fit() const {
    if (n < static_cast<std::size_t>(D) + 1) return std::nullopt;
    const double count = static_cast<double>(n);
    const Vec mx = sx / count, mv = sv / count;  // means, as offsets
    const Mat xx = sxx - count * mx * mx.transpose(), vx = svx - count * mv * mx.transpose();
    // A singular spread (a line of particles in 2D): the gradient across it is unknowable.
    Eigen::FullPivLU<Mat> lu(xx);
    lu.setThreshold(1e-12);
    if (lu.rank() < D) return std::nullopt;
    const Mat L = vx * lu.inverse();
    const Vec xm = x0 + mx, vm = v0 + mv;
    VelocityFit fit;
    fit.L.template topLeftCorner<D, D>() = L;
    fit.c.template head<D>() = vm - L * xm;
    return fit;
  }
};

/// The fit over n particles' positions x and velocities v (D per row): one pass for the
/// sums, and on request a second for the residual.
template <int D>
std::optional<VelocityFit> fit_velocity_gradient(std::span<const double> x,
                                                 std::span<const double> v, std::size_t n,
                                                 bool residual) {
  using Vec = Eigen::Matrix<double, D, 1>;
  const auto s = VelocityFitSums<D>::of(x.data(), v.data(), n);
  auto fit = s.fit();
  if (!fit || !residual) return fit;
  auto xr = [&](std::size_t r) { return Eigen::Map<const Vec>(x.data() + r * D); };
  auto vr = [&](std::size_t r) { return Eigen::Map<const Vec>(v.data() + r * D); };
  const double count = static_cast<double>(n);
  const Vec mx = s.sx / count, mv = s.sv / count;
  const Eigen::Matrix<double, D, D> L = fit->L.template topLeftCorner<D, D>();
  const double vv = s.svv - count * mv.squaredNorm();
  // Summed, not taken from the sums above: for a nearly affine field those cancel to noise.
  double rr = 0.0;
  for (std::size_t r = 0; r < n; ++r)
    rr += (vr(r) - s.v0 - mv - L * (xr(r) - s.x0 - mx)).squaredNorm();
  if (vv > 0.0) fit->relative_residual = std::sqrt(rr / vv);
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
