// Trajectory sources: what the runner reads frames from. Readers know nothing of measures;
// the runner tells them which columns some needed node declares, and they read only those.
#pragma once

#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "granpipe/frame.hpp"
#include "granpipe/schema.hpp"

namespace granpipe::io {

/// Which columns to read. `all` reads everything the source has (inspect, convert).
struct ColumnRequest {
  bool all = true;
  std::set<std::string> particle_columns;  ///< "id" is always read (rows are keyed by id)
  bool contacts = false;
  std::set<std::string> contact_columns;  ///< "i", "j", "shift" always come with contacts
};

/// What a source holds, learned without reading every frame.
struct SourceInfo {
  std::string path;                 ///< the main file, for messages
  std::vector<std::string> inputs;  ///< every file the source reads (provenance, resume key)
  std::string format;
  std::int64_t frames = 0;
  int dim = 3;
  std::vector<ColumnSpec> particle_columns;
  bool has_contacts = false;
  std::vector<ColumnSpec> contact_columns;
  bool has_cell_velocity_gradient = false;
  bool contacts_from_geometry = false;  ///< contacts are detected, not read from the file
  /// For provenance, in words: where velocities and the mean field come from.
  std::string rates = "none";
  std::string mean_field = "none";
  /// The unit style of the numbers (unit_styles.hpp: lj, real, si, ...); empty when the
  /// source does not say (a LAMMPS dump never does).
  std::string units;
};

class TrajectorySource {
 public:
  virtual ~TrajectorySource() = default;
  virtual const SourceInfo& info() const = 0;
  /// Reads frame `index` (0-based, random access).
  /// @throws FileIOError naming file, frame and element on malformed or unreadable data.
  virtual Frame read(std::int64_t index, const ColumnRequest& request) = 0;
  /// Step and time of a frame without reading its tables (cheap).
  virtual FrameInfo read_info(std::int64_t index) = 0;
};

}  // namespace granpipe::io
