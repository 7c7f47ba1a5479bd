// The least-squares affine fit v = L x + c to particle velocities: the mean field of a frame
// without a deforming cell (MEASURES.md "Kinematics"), shared by the sources (io/) and the
// mean_field measure's diagnostics.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <optional>

#include "granpipe/frame.hpp"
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
inline std::optional<VelocityFit> fit_velocity_gradient(const Table& particles, int d) {
  const Column* xc = particles.find(particle_col::kPosition);
  const Column* vc = particles.find(particle_col::kVelocity);
  const std::size_t n = particles.rows();
  if (!xc || !vc || n < static_cast<std::size_t>(d) + 1) return std::nullopt;
  Eigen::VectorXd xm = Eigen::VectorXd::Zero(d), vm = Eigen::VectorXd::Zero(d);
  for (std::size_t r = 0; r < n; ++r) {
    xm += xc->row<double>(r);
    vm += vc->row<double>(r);
  }
  xm /= static_cast<double>(n);
  vm /= static_cast<double>(n);
  Eigen::MatrixXd xx = Eigen::MatrixXd::Zero(d, d), vx = Eigen::MatrixXd::Zero(d, d);
  double vv = 0.0;
  for (std::size_t r = 0; r < n; ++r) {
    const Eigen::VectorXd dx = xc->row<double>(r) - xm, dv = vc->row<double>(r) - vm;
    xx += dx * dx.transpose();
    vx += dv * dx.transpose();
    vv += dv.squaredNorm();
  }
  // A singular spread (a line of particles in 2D): the gradient across it is unknowable.
  Eigen::FullPivLU<Eigen::MatrixXd> lu(xx);
  lu.setThreshold(1e-12);
  if (lu.rank() < d) return std::nullopt;
  const Eigen::MatrixXd L = vx * lu.inverse();
  VelocityFit fit;
  fit.L.topLeftCorner(d, d) = L;
  fit.c.head(d) = vm - L * xm;
  double rr = 0.0;
  for (std::size_t r = 0; r < n; ++r)
    rr += (vc->row<double>(r) - vm - L * (xc->row<double>(r) - xm)).squaredNorm();
  if (vv > 0.0) fit.relative_residual = std::sqrt(rr / vv);
  return fit;
}

}  // namespace granpipe
