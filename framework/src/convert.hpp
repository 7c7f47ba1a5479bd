// granpipe convert: a trajectory from one format to another, frame by frame.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace granpipe {

struct ConvertOptions {
  /// A trajectory (.h5/.h5md, .dump/.lammpstrj[.gz]) or a YAML file whose `source:` block
  /// says how to read one (LAMMPS contact dumps, column maps, frame selection, ...).
  std::filesystem::path in;
  /// .h5/.h5md: H5MD. .dump/.lammpstrj: LAMMPS dump custom (+ dump local for contacts).
  std::filesystem::path out;
  std::filesystem::path contacts_out;  ///< LAMMPS output: the dump local; default OUT-derived
  std::string format = "auto";         ///< of `in` when it is a trajectory
  bool contacts = true;                ///< write the contacts the source has
  /// A 2D input written as a 3D slab this thick (pad_to_3d.hpp); 0: as it is.
  double as_3d = 0;
  /// The unit style IN's numbers are in (unit_styles.hpp), for an input that does not say (a
  /// LAMMPS dump) or says lj (reduced: what they stand for is the user's to declare). Empty:
  /// as IN says. An H5MD output records it; a dump cannot.
  std::string units;
  /// Rescale every dimensioned number into this style (e.g. real, which MDAnalysis reads
  /// with its defaults). Needs a physical input style. Empty: no rescaling.
  std::string to_units;
  bool progress = true;
};

struct ConvertReport {
  std::int64_t frames = 0;
  std::filesystem::path contacts_out;  ///< empty when no contact file was written
};

/// Streams every (selected) frame from `in` to `out`, one frame in memory at a time. The
/// outputs are written under temporary names and renamed when complete, so a failed
/// conversion leaves no partial file behind.
/// @throws PipelineError / InputError (usage), FileIOError (input or output), naming the
///         file and frame.
ConvertReport convert(const ConvertOptions& options);

}  // namespace granpipe
