// Runs a validated DAG over a source's frames and writes the results directory.
#pragma once

#include <filesystem>
#include <string>

#include "granpipe_io/source.hpp"
#include "pipeline_graph.hpp"

namespace granpipe {

/// Exit codes `granpipe` documents (README) and scripts rely on.
enum ExitCode : int {
  kExitOk = 0,
  kExitUsage = 2,       ///< invalid pipeline or command line; nothing was run
  kExitInput = 3,       ///< an input file could not be read
  kExitPluginLoad = 4,  ///< a plugin was refused
  kExitNodeFailed = 5,  ///< a node failed on a frame (finished frames are kept)
};

struct RunOptions {
  std::filesystem::path out_dir;
  int jobs = 0;  ///< 0 = all cores
  bool resume = false;
  bool progress = true;
  std::string command_line;
};

struct RunReport {
  int exit_code = kExitOk;
  std::int64_t frames_total = 0, frames_computed = 0, frames_resumed = 0;
  std::string error;  ///< the first failure, with node, plugin and frame
};

/// Computes every selected frame (skipping finished ones with resume), then assembles
/// results.h5 and the CSV series. Never throws for a failing frame: the report says.
RunReport run_pipeline(const PipelineSpec& spec, const Dag& dag, io::TrajectorySource& source,
                       const RunOptions& options);

}  // namespace granpipe
