// The step's kick and drift over a range of particles, in a loop without branches or calls
// that the compiler vectorises (contact_lanes.cpp's way): the velocities changed by FIRE's
// mix, kicked by the forces (with local damping), the positions moved by the step's affine
// map and their own velocity, the spins and accumulated rotations; and what the step's checks
// read: the largest squared speed and the largest squared displacement off the affine map
// since the list's build.
#pragma once

#include <cstddef>

#include "granpipe_sim/dem/types.hpp"

namespace granpipe::sim::dem {

enum class MixKind { kNone, kMix, kStop };

template <int D>
struct KickDrift {
  // Particles' arrays (components interleaved, as the System's vectors of Vec<D> store them).
  double* x;
  double* u;
  const double* f;
  double* w;  ///< spins: 1 a particle in 2D, 3 in 3D
  double* rotation;
  const double* torque;
  const double* m;
  const double* inertia;
  const double* r;
  const double* x_at_build;  ///< read only when `track`
  std::size_t lo = 0, hi = 0;
  Mat<D> M;  ///< the step's affine map I + L dt
  Mat<D> F;  ///< the map from the build's cell to the new one (when `track`)
  Vec<D> origin;
  double dt = 0, alpha = 0;  ///< the step, local damping
  MixKind mix = MixKind::kNone;
  double keep = 1, scale = 0;  ///< kMix: u <- keep u + scale f
  bool track = false;          ///< the displacement off the affine map since the build
};

struct KickDriftSums {
  double largest = 0;  ///< the largest |u|^2 (NaN when one is NaN)
  double worst = 0;    ///< the largest squared displacement off the affine map since the build
  double rmax = 0;     ///< the largest radius
};

KickDriftSums kick_drift(const KickDrift<2>& k);
KickDriftSums kick_drift(const KickDrift<3>& k);

}  // namespace granpipe::sim::dem
