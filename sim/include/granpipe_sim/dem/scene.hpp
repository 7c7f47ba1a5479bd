// A DEM scene: particles, material, cell, protocol stages and output (granpipe simulate).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "granpipe_sim/dem/material.hpp"

namespace granpipe::sim::dem {

/// One protocol stage. Each cell axis is strain-controlled (a rate, from `strain` reached
/// linearly in log strain over `steps`), stress-controlled (a servo holds sigma_aa at its
/// target), or fixed. A compaction stage servos every axis to `mean_stress` and ends when the
/// stress is within `tolerance` and the unbalanced-force ratio below `unbalanced`.
struct Stage {
  std::string name;
  enum class Kind { kCompaction, kLoading } kind = Kind::kLoading;
  std::optional<double> friction;       ///< overrides the material's mu in this stage
  std::optional<double> local_damping;  ///< overrides the material's in this stage
  std::optional<double> normal_damping;  ///< overrides the material's in this stage (linear)
  double mean_stress = 5e-4;            ///< compaction target, x kn (x E for Hertz)
  double tolerance = 0.01;              ///< compaction: relative stress error to stop at
  double unbalanced = 1e-3;             ///< compaction: unbalanced-force ratio to stop at
  std::int64_t steps = 0;               ///< loading: length; compaction: the most it may take
  std::map<int, double> strain;         ///< axis -> engineering strain reached at the end
  std::map<int, std::optional<double>>
      stress;             ///< axis -> target x kn (E for Hertz; nullopt: as it starts)
  double max_rate = 0.0;  ///< servo's largest strain rate per time (0: from the time step)
  /// How the packing comes to rest (a compaction between servo moves, a quasi-static loading
  /// at each increment). kDamping: the stage's local damping at its fixed step; kFire: FIRE
  /// (fire.hpp) with no local damping, its step up to `fire_max_step` x the critical step.
  enum class Relaxation { kDamping, kFire } relaxation = Relaxation::kDamping;
  double fire_max_step = 0.5;
  /// Loading, quasi-static: after every `relax_every` loading steps the strain-controlled axes
  /// stop and the packing relaxes (stress-controlled axes still servoed) until the
  /// unbalanced-force ratio is below `unbalanced` and each held stress within `tolerance`, or
  /// for at most `relax_limit` steps. 0: plain dynamic loading.
  std::int64_t relax_every = 0;
  std::int64_t relax_limit = 100000;
};

/// A start from an existing packing instead of the random sparse one (`initial:` in a scene):
/// its particles (id, radius, position, velocity and angular velocity where the file has them)
/// and its cell; contact histories start at zero. The host reads it (framework's
/// initial_packing) and hands the frame to run_scene.
struct InitialState {
  std::filesystem::path from;   ///< relative paths are resolved against the scene's folder
  std::int64_t frame = 0;       ///< negative: from the end (-1 the last)
  std::string format = "auto";  ///< auto, h5md, lammps, liggghts, lammps_data
  std::string where;            ///< "SCENE:LINE:COL" of `initial.from`, for messages
};

struct Scene {
  std::filesystem::path file;  ///< for messages and relative paths
  int dimension = 2;
  std::int64_t particles = 1000;
  double d_min = 0.56, d_max = 1.7;  ///< diameters uniform in [d_min, d_max], rescaled to mean 1
  std::uint64_t seed = 1;
  double solid_fraction = 0.3;  ///< of the random sparse start
  bool dimension_given = false;         ///< the scene sets particles.dimension
  std::optional<InitialState> initial;  ///< start from this packing (then no count, diameters)
  Material material;
  /// Density scaling (`material.min_mass`): a particle lighter than this x the mean particle
  /// mass is given that mass, its moment of inertia scaled with it. 0: the masses of the
  /// density. The critical step is the lightest particle's, so this lengthens the step of a
  /// polydisperse packing; quasi-static loading does not depend on the masses.
  double min_mass = 0;
  double time_step = 0.2;  ///< fraction of the critical step; above 1 is refused
  double skin = 0.1;       ///< Verlet skin, x mean diameter
  /// Threads of the force and integration loops: results are reproducible for a given count
  /// (and differ in the last bits between counts, as the force sums are split differently).
  int threads = 1;
  bool threads_given = false;  ///< the scene file sets `threads` (else `simulate` uses all cores)
  std::vector<Stage> stages;
  std::filesystem::path trajectory = "trajectory.h5", thermo = "thermo.csv";
  std::int64_t thermo_every = 100;
  std::int64_t frames_every = 1000;  ///< in loading stages; a frame also ends each compaction
  std::int64_t rate_interval = 100;  ///< each frame's pair this many steps later (0: none)
  /// Steps between checkpoints (0: none): `granpipe simulate --resume` continues from the last.
  std::int64_t checkpoint_every = 0;
};

/// What a run of the scene holds in memory at its largest, estimated from the scene alone
/// (scene_memory.cpp): the particles' state, the neighbour pairs, a frame's tables.
struct MemoryEstimate {
  double bytes = 0;
  double pairs_per_particle = 0;
};
MemoryEstimate estimate_memory(const Scene& scene);

/// @throws InputError "FILE:LINE:COL: message" for every structural or value error: each
/// number finite and in range, each loading strain at most 1e-2 a step.
Scene parse_scene_file(const std::filesystem::path& file);
Scene parse_scene_text(const std::string& text, const std::filesystem::path& file);

}  // namespace granpipe::sim::dem
