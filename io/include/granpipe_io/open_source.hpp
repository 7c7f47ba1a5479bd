// Opens a trajectory source by format name.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "granpipe_io/source.hpp"

namespace granpipe::io {

/// Formats: "h5md", "lammps", "liggghts" (an atom dump with default options). "auto" picks by
/// extension: .h5/.h5md/.hdf5 => h5md; .dump/.lammpstrj (also .dump.gz) => lammps.
/// @throws FileIOError when the file cannot be opened; InputError for an unknown format.
std::unique_ptr<TrajectorySource> open_source(const std::string& format,
                                              const std::filesystem::path& path);

}  // namespace granpipe::io
