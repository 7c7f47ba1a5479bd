// A quasi-static producer of 2D disk packings: energy minimisation of soft frictionless
// disks (FIRE) in a periodic cell, isotropic compaction to a target mean stress, then
// strain-controlled biaxial steps, each relaxed to equilibrium. It stands in for the DEM
// producer (issue: "The DEM producer") where a small, real, jammed packing is all that is
// needed (the quickstart, tests). Quasi-static: there are no dynamics, so frames carry
// positions, radii, contact forces and the cell's (per-frame) velocity gradient, not
// particle velocities.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "granpipe/frame.hpp"

namespace granpipe::sim {

struct PackerOptions {
  int particles = 1000;
  std::uint64_t seed = 1;
  double d_min = 0.56, d_max = 1.7;  ///< diameters uniform in [d_min, d_max] x mean diameter 1
  double kn = 1.0;                   ///< normal stiffness (force/length)
  double initial_solid_fraction = 0.60;
  double target_mean_stress = 5e-4;  ///< in units of kn (paper: ~5e-4 kn)
  double compaction_step = 2e-3;     ///< linear strain per compaction increment
  int shear_frames = 10;             ///< biaxial frames after the compacted state
  double final_strain = -0.01;       ///< eps22 at the last frame; eps11 = -eps22 (area kept)
  double force_tolerance = 1e-4;     ///< FIRE stops at max |net force| < tol * mean contact force
  int max_fire_steps = 200000;
};

/// One relaxed state, ready for io::H5mdWriter (id, radius, position, force columns; the
/// contact table with i, j, shift, force; the cell and its velocity gradient per unit time,
/// taking one time unit per frame).
using FrameSink = std::function<void(const Frame&)>;

struct PackerReport {
  double solid_fraction = 0, mean_stress = 0, coordination = 0, mean_overlap = 0;
  int frames = 0;
  long long fire_steps = 0;
};

/// Runs compaction then the biaxial frames, handing each written frame to sink.
PackerReport run_quasistatic_packer(const PackerOptions& options, const FrameSink& sink);

}  // namespace granpipe::sim
