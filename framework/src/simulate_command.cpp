#include "simulate_command.hpp"

#include "initial_packing.hpp"

#include "directory_lock.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <thread>

#include "exit_code.hpp"
#include "granpipe_sim/dem/scene.hpp"
#include "granpipe_sim/dem/simulation.hpp"
#include "progress.hpp"
#include "segmented_trajectory.hpp"
#include "sha256.hpp"

namespace fs = std::filesystem;

namespace granpipe {

namespace {

/// The thermo CSV, appended to FILE.partial; a resume cuts it back to the checkpoint's bytes.
class ThermoFile {
 public:
  ThermoFile(fs::path final_path, bool fresh)
      : final_(std::move(final_path)), tmp_(final_.string() + ".partial") {
    if (fresh) std::ofstream(tmp_, std::ios::binary | std::ios::trunc);
    open();
  }
  void write(const std::string& text) {
    out_ << text;
    bytes_ += text.size();
  }
  std::uint64_t flush() {
    out_.flush();
    if (!out_) throw FileIOError(tmp_.string(), "write failed");
    return bytes_;
  }
  void keep_first(std::uint64_t bytes) {
    out_.close();
    if (!fs::exists(tmp_) || fs::file_size(tmp_) < bytes)
      throw FileIOError(tmp_.string(),
                        "holds fewer than the checkpoint's " + std::to_string(bytes) + " bytes");
    fs::resize_file(tmp_, bytes);
    open();
  }
  void finish() {
    flush();
    out_.close();
    fs::rename(tmp_, final_);
  }

 private:
  void open() {
    out_.open(tmp_, std::ios::binary | std::ios::app);
    if (!out_) throw FileIOError(tmp_.string(), "cannot open");
    bytes_ = fs::file_size(tmp_);
  }
  fs::path final_, tmp_;
  std::ofstream out_;
  std::uint64_t bytes_ = 0;
};

/// What the kernel says can be allocated without swapping (MemAvailable); 0 when unknown.
double available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kib = 0;
  std::string unit;
  while (in >> key >> kib >> unit)
    if (key == "MemAvailable:") return kib * 1024;
  return 0;
}

/// Refuses, before anything is allocated, a scene whose run cannot fit in memory.
void check_memory(const sim::dem::Scene& scene) {
  const auto e = sim::dem::estimate_memory(scene);
  const double avail = available_memory_bytes();
  spdlog::debug(
      "memory: the run needs about {:.3g} MiB ({:.1f} neighbour pairs a particle); "
      "{:.3g} MiB available",
      e.bytes / 1048576, e.pairs_per_particle, avail / 1048576);
  if (avail > 0 && e.bytes > avail)
    throw InputError(
        scene.file.string() + ": the run needs about " +
        std::to_string(static_cast<long long>(e.bytes / 1048576)) + " MiB (" +
        std::to_string(scene.particles) + " particles, skin " + std::to_string(scene.skin) +
        ": about " + std::to_string(static_cast<long long>(e.pairs_per_particle)) +
        " neighbour pairs each), and " + std::to_string(static_cast<long long>(avail / 1048576)) +
        " MiB are available: use fewer particles or a smaller skin");
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileIOError(file.string(), "cannot read the scene file");
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

int cmd_simulate(const SimulateOptions& o) {
  try {
    sim::dem::Scene scene = sim::dem::parse_scene_file(o.scene);
    // A start from an existing packing: read before anything is created, so that a bad file
    // costs nothing; its count and dimension are the scene's from here on (also on --resume,
    // whose checkpoint is of that dimension).
    std::optional<Frame> initial;
    if (scene.initial) {
      initial = read_initial_packing(*scene.initial, scene.dimension, scene.dimension_given);
      scene.dimension = initial->info.dim;
      scene.particles = static_cast<std::int64_t>(initial->particles.rows());
      spdlog::info("{}: starting from {} ({} particles, {}D; contact histories start at zero)",
                   o.scene.string(), scene.initial->from.string(), scene.particles,
                   scene.dimension);
    }
    // One default with `run -j`: all cores, but no more than one thread per kParticlesPerThread
    // particles: a step of 1,000 disks is too short for the pool's two wake-ups a step (2
    // threads ran the quickstart in 13.2 s against 7.1 s on one). A DEM run is reproducible
    // bit for bit for a given count, so the count is said, and -j N (or `threads:`) fixes it.
    constexpr std::int64_t kParticlesPerThread = 5000;
    if (o.threads > 0)
      scene.threads = o.threads;
    else if (!scene.threads_given)
      scene.threads = static_cast<int>(
          std::clamp<std::int64_t>(std::min<std::int64_t>(std::thread::hardware_concurrency(),
                                                          scene.particles / kParticlesPerThread),
                                   1, 256));
    spdlog::info(
        "{}: {} thread(s) (a run is reproducible bit for bit for a given count; -j N "
        "sets it)",
        o.scene.string(), scene.threads);
    check_memory(scene);
    const fs::path dir = o.out.empty() ? fs::current_path() : o.out;
    const DirectoryLock lock(dir, o.wait, o.command_line);  // one writer per folder
    const fs::path traj = dir / scene.trajectory, thermo_path = dir / scene.thermo;
    sim::dem::CheckpointOptions ck;
    ck.file = traj.string() + ".checkpoint";
    ck.every = scene.checkpoint_every;
    ck.resume = o.resume;
    ck.scene_key = sha256_hex(read_text(o.scene));
    if (o.resume && !fs::exists(ck.file))
      throw InputError(ck.file.string() + ": no checkpoint to resume from" +
                       (scene.checkpoint_every > 0
                            ? std::string(" (none was written yet, or the run finished)")
                            : " (the scene sets no output.checkpoint_every)"));
    if (!o.resume && fs::exists(ck.file)) {
      spdlog::warn("{}: discarding the checkpoint of an earlier run (--resume continues it)",
                   ck.file.string());
      fs::remove(ck.file);
    }
    SegmentedTrajectory trajectory(traj, scene.dimension, !o.resume);
    ThermoFile thermo(thermo_path, !o.resume);
    std::unique_ptr<Progress> bar;
    std::string bar_stage;
    sim::dem::SimulationSinks sinks;
    sinks.frame = [&](const Frame& f) { trajectory.append(f); };
    sinks.thermo = [&](const std::string& row) { thermo.write(row); };
    sinks.checkpoint = [&] {
      trajectory.seal();
      return thermo.flush();
    };
    sinks.resumed = [&](const sim::dem::ResumePoint& p) {
      trajectory.keep_first(p.frames);
      thermo.keep_first(p.thermo_bytes);
      spdlog::info("resuming {} at step {}: {} frame(s) kept", o.scene.string(), p.step, p.frames);
      if (p.threads != scene.threads)
        spdlog::warn(
            "the checkpoint was written with {} thread(s), this run uses {}: the result will "
            "differ from an uninterrupted run in the last bits (use -j {} to match it)",
            p.threads, scene.threads, p.threads);
    };
    auto last_status = std::chrono::steady_clock::now();
    sinks.progress = [&](const std::string& stage, std::int64_t done, std::int64_t total,
                         const std::string& status) {
      if (stage != bar_stage) {
        if (bar) bar->finish();
        bar = std::make_unique<Progress>(stage, total, !o.quiet);
        bar_stage = stage;
      }
      if (total > 0) {
        bar->update(done);
      } else if (!o.quiet &&
                 std::chrono::steady_clock::now() - last_status > std::chrono::seconds(10)) {
        // An open-ended stage (compaction): how far from its targets it is.
        last_status = std::chrono::steady_clock::now();
        spdlog::info("{}: {} steps; {}", stage, done, status);
      }
    };
    const sim::dem::SimulationReport r =
        sim::dem::run_scene(scene, sinks, ck, initial ? &*initial : nullptr);
    if (bar) bar->finish();
    const std::int64_t frames = trajectory.finish();
    thermo.finish();
    fs::remove(ck.file);  // the run is complete: nothing to resume
    spdlog::info("{} steps, {} frames; {} neighbour builds, {} dangerous; {} checkpoint(s)",
                 r.steps, frames, r.neighbour_builds, r.dangerous_builds, r.checkpoints);
    if (r.masses_raised > 0)
      spdlog::info("density scaling (material.min_mass): {} particle(s) given the mass {:.6g}",
                   r.masses_raised, r.raised_mass);
    if (r.dangerous_builds > 0)
      spdlog::warn("{} neighbour build(s) found a touching pair the previous list lacked: a "
                   "particle crossed the skin between builds and contacts may have been missed "
                   "for a step; use a larger skin or a smaller time_step",
                   r.dangerous_builds);
    for (const auto& st : r.stages) {
      if (!st.converged)
        spdlog::warn(
            "stage {} did not reach its targets in {} steps (mean stress {:.4g}, "
            "unbalanced force ratio {:.3g}): give it more steps or looser targets",
            st.name, st.steps, st.mean_stress, st.unbalanced);
      // A step above the stable one need not blow up: local damping can hold the packing in
      // a ringing state whose forces are far out of balance (sim/README.md, "Density
      // scaling"). A quasi-static stage ends far below this.
      else if (st.unbalanced > 1e-2)
        spdlog::warn(
            "stage {} ended at an unbalanced force ratio of {:.3g}, far from equilibrium: the "
            "time step may be unstable (lower time_step, above all with material.min_mass or "
            "dashpots) or the loading too fast for a quasi-static result",
            st.name, st.unbalanced);
      spdlog::info(
          "stage {}: {} steps{} in {:.1f} s (time step {:.4g}, {} of the critical {:.4g}), mean "
          "stress {:.4g}, unbalanced force ratio {:.3g}, coordination {:.3f}, solid fraction "
          "{:.4f}",
          st.name, st.steps, st.converged ? "" : " (did not converge)", st.seconds, st.dt,
          scene.time_step, st.critical_dt, st.mean_stress, st.unbalanced, st.coordination,
          st.solid_fraction);
      if (st.relaxations > 0)
        spdlog::info(
            "stage {}: {} relaxations in {} steps beside the loading's, at rest at an unbalanced "
            "force ratio of {:.3g} on average, {:.3g} at most",
            st.name, st.relaxations, st.relax_steps, st.relaxed_unbalanced_mean,
            st.relaxed_unbalanced_max);
      if (st.unrelaxed > 0)
        spdlog::warn(
            "stage {}: {} of {} relaxations stopped at relax_limit before coming to rest: raise "
            "relax_limit or loosen unbalanced",
            st.name, st.unrelaxed, st.relaxations);
    }
    std::cout << traj.string() << "\n" << thermo_path.string() << "\n";
    return kExitOk;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return exit_code_of(e);
  }
}

}  // namespace granpipe
