// Opens the pipeline's source: the YAML source block turned into a reader's options.
#pragma once

#include <memory>

#include "granpipe_io/source.hpp"
#include "pipeline_file.hpp"

namespace granpipe {

/// @throws PipelineError (file:line:col) for a malformed source block; FileIOError when a
///         file cannot be read.
std::unique_ptr<io::TrajectorySource> open_pipeline_source(const PipelineSpec& spec);

}  // namespace granpipe
