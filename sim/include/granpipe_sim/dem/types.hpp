// Small fixed-size algebra of the DEM core, for D = 2 (disks) and D = 3 (spheres). The
// dimension is a template parameter so that a 2D run carries no 3D arithmetic: in 2D an
// angular quantity is one number, in 3D a vector.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross
#include <Eigen/LU>        // inverse, determinant

namespace granpipe::sim::dem {

template <int D>
using Vec = Eigen::Matrix<double, D, 1>;
template <int D>
using Mat = Eigen::Matrix<double, D, D>;
/// Angular velocity or torque: a scalar (about z) in 2D, a vector in 3D.
template <int D>
using Spin = Eigen::Matrix<double, D == 2 ? 1 : 3, 1>;

/// omega x r, the velocity of a point at r from the centre of a body spinning at omega.
inline Vec<2> spin_cross(const Spin<2>& w, const Vec<2>& r) {
  return {-w[0] * r[1], w[0] * r[0]};
}
inline Vec<3> spin_cross(const Spin<3>& w, const Vec<3>& r) {
  return w.cross(r);
}

/// r x f, the torque of a force f applied at r from the centre.
inline Spin<2> torque_of(const Vec<2>& r, const Vec<2>& f) {
  return Spin<2>(r[0] * f[1] - r[1] * f[0]);
}
inline Spin<3> torque_of(const Vec<3>& r, const Vec<3>& f) {
  return r.cross(f);
}

}  // namespace granpipe::sim::dem
