// Runs a scene: a random sparse packing, then its stages, writing frames (each with its rate
// pair rate_interval steps later) and a thermo series.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "granpipe/frame.hpp"
#include "granpipe_sim/dem/scene.hpp"

namespace granpipe::sim::dem {

/// Where a resumed run picks up: what of the outputs the checkpoint accounts for.
struct ResumePoint {
  std::int64_t step = 0;           ///< the system's step count at the checkpoint
  std::int64_t frames = 0;         ///< frames emitted before it (later ones are emitted again)
  std::uint64_t thermo_bytes = 0;  ///< thermo text written before it
  int threads = 1;                 ///< of the run that wrote it (another count is not bitwise)
};

struct SimulationSinks {
  std::function<void(const Frame&)> frame;         ///< each output frame, in order
  std::function<void(const std::string&)> thermo;  ///< CSV text: the header line, then rows
  /// (stage, steps done in it, its planned steps or 0 when open-ended, a status line) every
  /// thermo row
  std::function<void(const std::string&, std::int64_t, std::int64_t, const std::string&)> progress;
  /// Before each checkpoint is written: makes every frame and thermo row so far durable and
  /// returns the thermo bytes written so far (kept in the checkpoint).
  std::function<std::uint64_t()> checkpoint;
  /// Once, on resuming, before anything new is emitted: the outputs to keep.
  std::function<void(const ResumePoint&)> resumed;
};

struct CheckpointOptions {
  std::filesystem::path file;  ///< written as FILE.partial, then renamed
  std::int64_t every = 0;      ///< steps between checkpoints (0: none)
  bool resume = false;         ///< continue from `file` instead of starting afresh
  /// Identifies the scene (a hash of its text): a checkpoint of another scene is refused.
  std::string scene_key;
};

/// A stage's outcome; the state is its last frame's (before that frame's rate pair).
struct StageReport {
  std::string name;
  std::int64_t steps = 0;
  bool converged = true;  ///< compaction: reached its targets before its step limit
  double mean_stress = 0, unbalanced = 0, coordination = 0, solid_fraction = 0;
  double seconds = 0;              ///< wall time of the stage (its frames and thermo included)
  double dt = 0, critical_dt = 0;  ///< the stage's time step (its friction sets the critical one)
  /// A quasi-static loading (relax_every): its relaxations, the steps they took (beside the
  /// stage's `steps` of loading), those that hit relax_limit, and the unbalanced-force ratio
  /// each ended at (mean and largest). The loading steps' own ratio is in the thermo rows.
  std::int64_t relaxations = 0, relax_steps = 0, unrelaxed = 0;
  double relaxed_unbalanced_mean = 0, relaxed_unbalanced_max = 0;
};

struct SimulationReport {
  std::vector<StageReport> stages;
  std::int64_t frames = 0, steps = 0;
  std::int64_t neighbour_builds = 0, dangerous_builds = 0;
  std::int64_t checkpoints = 0;    ///< written by this process
  std::int64_t resumed_from = -1;  ///< the step it resumed at (-1: started afresh)
  /// Density scaling (scene.min_mass): the particles made heavier at the start, and the mass
  /// they were raised to (a resumed run has its masses from the checkpoint: 0 and 0 here).
  std::int64_t masses_raised = 0;
  double raised_mass = 0;
};

/// Runs the scene from its start, or from the checkpoint when `checkpoint.resume`: the outputs
/// of a resumed run (after the sinks drop what came after the checkpoint) equal an
/// uninterrupted run's bit for bit, for the same thread count.
/// @throws InputError for a scene that cannot run (e.g. more particles than fit), FileIOError
/// for a checkpoint that cannot be read or belongs to another scene.
/// `initial`: the packing to start from when the scene has `initial:` (a frame the host read
/// from initial.from; packing_from checks it), else nullptr and the random sparse start.
SimulationReport run_scene(const Scene& scene, const SimulationSinks& sinks,
                           const CheckpointOptions& checkpoint = {},
                           const Frame* initial = nullptr);

}  // namespace granpipe::sim::dem
