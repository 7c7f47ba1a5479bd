// Runs a scene: a random sparse packing, then its stages, writing frames (each with its rate
// pair rate_interval steps later) and a thermo series.
#pragma once

#include <functional>
#include <string>

#include "granpipe/frame.hpp"
#include "granpipe_sim/dem/scene.hpp"

namespace granpipe::sim::dem {

struct SimulationSinks {
  std::function<void(const Frame&)> frame;         ///< each output frame, in order
  std::function<void(const std::string&)> thermo;  ///< CSV text: the header line, then rows
  /// (stage, steps done in it, its planned steps or 0 when open-ended, a status line) every
  /// thermo row
  std::function<void(const std::string&, std::int64_t, std::int64_t, const std::string&)> progress;
};

struct StageReport {
  std::string name;
  std::int64_t steps = 0;
  bool converged = true;  ///< compaction: reached its targets before its step limit
  double mean_stress = 0, unbalanced = 0, coordination = 0, solid_fraction = 0;
  double seconds = 0;  ///< wall time of the stage (its frames and thermo included)
};

struct SimulationReport {
  std::vector<StageReport> stages;
  std::int64_t frames = 0, steps = 0;
  double dt = 0, critical_dt = 0;
  std::int64_t neighbour_builds = 0, dangerous_builds = 0;
};

/// @throws InputError for a scene that cannot run (e.g. more particles than fit).
SimulationReport run_scene(const Scene& scene, const SimulationSinks& sinks);

}  // namespace granpipe::sim::dem
