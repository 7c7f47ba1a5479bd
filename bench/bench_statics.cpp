// Benchmarks of the static measures (issue "Topology, fabric, particle stress and rotation"):
// per-frame time and peak memory of each measure, run through the real plugin loader as the
// pipeline runs them, on 10,816 and 10^6 disks (2D) and ~10^5 spheres (3D). Figures, not
// pass/fail. The packings are jittered lattices (hexagonal in 2D, simple cubic in 3D) with
// 10% of the sites empty, polydisperse radii and normal contact forces.
// Usage: bench_statics [--quick]
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "allocator_policy.hpp"
#include "bench_measures.hpp"

using namespace granpipe;
using namespace granpipe::bench;

int main(int argc, char** argv) {
  granpipe::apply_allocator_policy(argv, true);  // as granpipe run sets malloc
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  spdlog::set_level(spdlog::level::warn);
  Bench b;
  scene(b, 104, 2, 10);                            // 10,816 sites
  scene(b, quick ? 300 : 1054, 2, quick ? 3 : 3);  // ~10^6 particles after the vacancies
  scene(b, quick ? 25 : 48, 3, 3);                 // ~10^5 spheres
  return 0;
}
