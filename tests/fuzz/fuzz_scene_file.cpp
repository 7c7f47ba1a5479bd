// libFuzzer target for the DEM scene file: the bytes are a scene YAML; parsing it and
// estimating its run's memory must either succeed, with every number finite and in range, or
// throw granpipe::Error; never crash or let another exception escape.
//   build: see tests/fuzz/CMakeLists.txt (clang, -DGRANPIPE_FUZZ=ON)
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "granpipe/error.hpp"
#include "granpipe_sim/dem/scene.hpp"

namespace {
void require(bool ok) {
  if (!ok) std::abort();  // an accepted scene with a number the run cannot use
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace granpipe::sim::dem;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const Scene s = parse_scene_text(text, "/fuzz/scene.yaml");
    require(s.particles >= 1 && (s.dimension == 2 || s.dimension == 3));
    require(std::isfinite(s.d_min) && s.d_min > 0 && s.d_max >= s.d_min);
    require(std::isfinite(s.skin) && s.skin > 0 && s.time_step > 0 && s.time_step <= 1);
    require(std::isfinite(s.material.kn) && s.material.kn > 0);
    require(std::isfinite(s.material.mu) && s.material.mu >= 0);
    require(s.material.local_damping >= 0 && s.material.local_damping < 1);
    require(s.thermo_every >= 1 && s.frames_every >= 1 && !s.stages.empty());
    for (const Stage& g : s.stages) {
      for (const auto& [axis, e] : g.strain) require(std::isfinite(e) && e > -1);
      for (const auto& [axis, t] : g.stress) require(!t || (std::isfinite(*t) && *t > 0));
      require(!g.friction || (std::isfinite(*g.friction) && *g.friction >= 0));
    }
    const MemoryEstimate m = estimate_memory(s);
    require(std::isfinite(m.bytes) && m.bytes > 0);
  } catch (const granpipe::Error&) {
  }
  return 0;
}
