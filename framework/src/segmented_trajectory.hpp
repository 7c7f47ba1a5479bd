// A trajectory written in segments, so that a killed run loses only what came after its last
// checkpoint. An HDF5 file being appended to is not safe to kill: the frames of the open
// segment are in a `.partial` file, and each checkpoint first seals it (closed, renamed),
// so every sealed segment is a complete H5MD file. The finished run merges them into one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>

#include "granpipe/frame.hpp"
#include "granpipe_io/h5md_writer.hpp"

namespace granpipe {

class SegmentedTrajectory {
 public:
  /// Segments go in `final_path` + ".parts/". `fresh`: drop any segments of an earlier run.
  SegmentedTrajectory(std::filesystem::path final_path, int dim, bool fresh);
  ~SegmentedTrajectory();

  void append(const Frame& frame);
  /// Closes the open segment (when it has frames): everything appended so far is durable.
  void seal();
  /// Keeps the first `frames` frames: drops the open segment and the sealed ones that start
  /// at or after `frames`. @throws FileIOError when the segments kept do not hold exactly
  /// `frames` frames (a damaged or foreign folder).
  void keep_first(std::int64_t frames);
  /// Seals, merges the segments into `final_path` (through final_path.partial) and removes
  /// the folder. Returns the frames written.
  std::int64_t finish();

 private:
  std::filesystem::path segment_path(std::int64_t first, bool partial) const;

  std::filesystem::path final_, dir_;
  int dim_;
  std::unique_ptr<io::H5mdWriter> open_;
  std::int64_t open_first_ = 0;  // index of the open segment's first frame
  std::int64_t frames_ = 0;      // frames appended (or kept) in all
};

}  // namespace granpipe
