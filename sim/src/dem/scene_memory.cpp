// What a scene's run holds in memory, estimated from the scene alone, so that a count or a
// skin that cannot fit is refused before anything is allocated (a bare std::bad_alloc, or
// the machine swapping, otherwise).
#include <algorithm>
#include <cmath>

#include "granpipe_sim/dem/scene.hpp"
#include "granpipe_sim/dem/system.hpp"

namespace granpipe::sim::dem {

namespace {
template <int D>
MemoryEstimate estimate(const Scene& s) {
  MemoryEstimate e;
  const double n = static_cast<double>(s.particles);
  // Diameters are rescaled to a mean of 1: the largest is d_max / mean(d_min, d_max). Pairs
  // are listed within d_i/2 + d_j/2 + skin; at the densest packing (solid fraction 0.9 in 2D,
  // 0.65 in 3D) a particle has 4 phi c^2 (2D) or 8 phi c^3 (3D) centres within c of its own.
  const double d_max = s.d_max / (0.5 * (s.d_min + s.d_max));
  const double c = d_max + s.skin;
  const double within = D == 2 ? 4 * 0.9 * c * c : 8 * 0.65 * c * c * c;
  e.pairs_per_particle = std::min(0.5 * within, 0.5 * n);
  // Per particle: the state (id, x, u, f, w, torque, r, m, I, x at the last build), the
  // per-thread force parts, and a frame's tables as emitted (particles, and about 2 D
  // contacts each with i, j, shift, force, point).
  const double spin = D == 2 ? 1 : 3;
  const double state = 8 + 8 * (4 * D + 2 * spin + 3);
  const double parts = static_cast<double>(std::max(1, s.threads)) * 8 * (D + spin);
  const double frame = 8 * (2 + 3 * D + spin) + 2 * D * (16 + 4 * D + 16 * D);
  e.bytes = n * (state + parts + frame + e.pairs_per_particle * sizeof(Pair<D>));
  return e;
}
}  // namespace

MemoryEstimate estimate_memory(const Scene& s) {
  return s.dimension == 2 ? estimate<2>(s) : estimate<3>(s);
}

}  // namespace granpipe::sim::dem
