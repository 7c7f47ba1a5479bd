// `granpipe simulate SCENE.yaml`: runs a DEM scene (sim/README.md) into its H5MD trajectory and
// thermo CSV, with checkpoints and --resume.
#pragma once

#include <filesystem>

namespace granpipe {

struct SimulateOptions {
  std::filesystem::path scene, out;  ///< out: the folder for the outputs (default: current)
  int threads = 0;                   ///< 0: the scene's
  bool resume = false;               ///< continue from the checkpoint
  bool quiet = false;
  bool wait = false;         ///< wait for another granpipe writing into `out`, not refuse
  std::string command_line;  ///< for the lock's note of who holds it
};

/// Returns the exit code (README "Exit codes").
int cmd_simulate(const SimulateOptions& options);

}  // namespace granpipe
